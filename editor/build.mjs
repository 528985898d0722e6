// Build the page of `bondsim edit`: bundle src/ with esbuild into the Python package's
// static folder and copy the HTML and CSS (mathematics is MathML, laid out by the browser).
// The output is committed, so `pip install bondsim` needs no Node.
//   node build.mjs          write the files
//   node build.mjs --check  exit 1 when the committed files differ from a fresh build
import { createHash } from "node:crypto";
import { readFileSync, readdirSync, writeFileSync, mkdirSync, existsSync, statSync } from "node:fs";
import { dirname, join, relative } from "node:path";
import { fileURLToPath } from "node:url";
import * as esbuild from "esbuild";

const here = dirname(fileURLToPath(import.meta.url));
const out = join(here, "..", "src", "bondsim", "edit", "static");

function files(folder) {
  return readdirSync(folder).flatMap((name) => {
    const path = join(folder, name);
    return statSync(path).isDirectory() ? files(path) : [path];
  });
}

// The fingerprint of everything the bundle is made from; tests/edit/test_bundle.py computes
// the same sum without Node, so a source edited without a rebuild fails the tests anywhere.
export function fingerprint() {
  const inputs = ["build.mjs", "package.json", "package-lock.json",
    ...files(join(here, "src")).map((p) => relative(here, p).split("\\").join("/"))].sort();
  const hash = createHash("sha256");
  for (const name of inputs) {
    hash.update(name + "\0");
    hash.update(readFileSync(join(here, name)));
    hash.update("\0");
  }
  return hash.digest("hex");
}

async function build() {
  const result = await esbuild.build({
    entryPoints: [join(here, "src", "main.js")],
    bundle: true,
    format: "iife",
    target: "es2020",
    minify: true,
    legalComments: "eof",
    write: false,
    banner: { js: `/* bondsim edit: built by editor/build.mjs from sources ${fingerprint()} */` },
  });
  const outputs = { "editor.js": result.outputFiles[0].contents };
  for (const name of ["index.html", "style.css"]) outputs[name] = readFileSync(join(here, "src", name));
  return outputs;
}

const outputs = await build();
if (process.argv.includes("--check")) {
  const stale = Object.entries(outputs).filter(([name, bytes]) => {
    const path = join(out, name);
    return !existsSync(path) || !Buffer.from(bytes).equals(readFileSync(path));
  }).map(([name]) => name);
  if (stale.length) {
    console.error(`out of date (run npm run build in editor/): ${stale.join(", ")}`);
    process.exit(1);
  }
  console.log("the committed bundle is up to date");
} else {
  for (const [name, bytes] of Object.entries(outputs)) {
    mkdirSync(dirname(join(out, name)), { recursive: true });
    writeFileSync(join(out, name), bytes);
  }
  console.log(`wrote ${Object.keys(outputs).length} files to ${relative(process.cwd(), out)}`);
}
