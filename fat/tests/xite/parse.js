// Parses each VRML file named on the command line with X_ITE (x_ite-node)
// and prints one JSON line per file, with what a browser would draw: the
// Shapes reachable through grouping nodes and their vertex counts. A file fails when X_ITE throws or
// reports anything on the console (it logs unknown nodes and fields there
// instead of throwing). Exit status 1 when any file failed.
const X3D = require("x_ite-node");
const fs = require("fs");

function shapes(nodes, out) {
  for (const n of nodes) {
    if (!n) continue;
    const type = n.getNodeTypeName();
    if (type === "Shape") {
      const g = n.geometry;
      out.push(g && g.getNodeTypeName() === "IndexedFaceSet" && g.coord ? g.coord.point.length : 0);
    } else if (n.children !== undefined && type !== "Inline") {
      shapes(Array.from(n.children), out);
    }
  }
  return out;
}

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
      result = {
        file,
        ok: messages.length === 0,
        roots: scene.rootNodes.length,
        protos: scene.protos.length,
        shapes: shapes(Array.from(scene.rootNodes), []),
        messages,
      };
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
