// Validate one .glb/.gltf file with the Khronos glTF validator (npm package gltf-validator).
// Usage: node tools/gltf-validate.mjs FILE
// Prints a one-line summary and every issue; exits 0 when the report has no errors,
// 1 when it has errors, 2 on usage problems or when the validator is not installed.
// The validator is looked up in .validators/node_modules (tools/install-validators.sh),
// or in the folder named by LINKC_VALIDATORS_DIR.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const prefix = process.env.LINKC_VALIDATORS_DIR || path.join(here, "..", ".validators");
const require = createRequire(path.join(prefix, "node_modules", "noop.js"));

const file = process.argv[2];
if (!file || process.argv.length > 3) {
  console.error("usage: node tools/gltf-validate.mjs FILE.glb|FILE.gltf");
  process.exit(2);
}

let validator;
try {
  validator = require("gltf-validator");
} catch (err) {
  console.error(`gltf-validator not found under ${prefix}: run tools/install-validators.sh`);
  process.exit(2);
}

const dir = path.dirname(path.resolve(file));
const data = new Uint8Array(readFileSync(file));
try {
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        try {
          resolve(new Uint8Array(readFileSync(path.join(dir, decodeURIComponent(uri)))));
        } catch (e) {
          reject(e.toString());
        }
      }),
  });
  const issues = report.issues;
  console.log(
    `${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
      `${issues.numInfos} infos, ${issues.numHints} hints`
  );
  for (const m of issues.messages) {
    const sev = ["error", "warning", "info", "hint"][m.severity] ?? String(m.severity);
    console.log(`${sev}: ${m.code}: ${m.message} (${m.pointer ?? ""})`);
  }
  process.exit(issues.numErrors > 0 ? 1 : 0);
} catch (err) {
  console.error(`${file}: validation failed: ${err}`);
  process.exit(1);
}
