// node validate.mjs FILE.glb -> one JSON line: the Khronos glTF-Validator's
// counts and its first messages. Exit code 0 whatever the report says; the
// Rust test reads the counts.
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

const file = process.argv[2];
const data = new Uint8Array(fs.readFileSync(file));
const report = await validator.validateBytes(data, {
  uri: path.basename(file),
  maxIssues: 50,
  externalResourceFunction: (uri) =>
    Promise.resolve(new Uint8Array(fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(uri))))),
});
console.log(JSON.stringify({
  validatorVersion: report.validatorVersion,
  errors: report.issues.numErrors,
  warnings: report.issues.numWarnings,
  infos: report.issues.numInfos,
  hints: report.issues.numHints,
  messages: report.issues.messages.slice(0, 10),
  info: report.info,
}));
