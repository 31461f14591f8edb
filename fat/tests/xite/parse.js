// Parses each VRML file named on the command line with X_ITE (x_ite-node)
// and prints one JSON line per file. A file fails when X_ITE throws or
// reports anything on the console (it logs unknown nodes and fields there
// instead of throwing). Exit status 1 when any file failed.
const X3D = require("x_ite-node");
const fs = require("fs");

async function main() {
  const canvas = X3D.createBrowser();
  const browser = canvas.browser;
  let failed = 0;
  for (const file of process.argv.slice(2)) {
    const messages = [];
    const saved = [console.log, console.warn, console.error, console.info];
    console.warn = console.error = console.info = (...a) => messages.push(a.join(" "));
    console.log = (...a) => messages.push(a.join(" "));
    let result;
    try {
      const scene = await browser.createX3DFromString(fs.readFileSync(file, "utf8"));
      result = { file, ok: messages.length === 0, roots: scene.rootNodes.length, protos: scene.protos.length, messages };
    } catch (e) {
      result = { file, ok: false, error: String((e && e.message) || e), messages };
    }
    [console.log, console.warn, console.error, console.info] = saved;
    if (!result.ok) failed++;
    console.log(JSON.stringify(result));
  }
  browser.dispose();
  process.exit(failed ? 1 : 0);
}

main();
