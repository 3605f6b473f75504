// Runs the Khronos glTF validator (npm package gltf-validator) on one .gltf or .glb file and
// prints a one-line summary plus every error; exit status 0 = no errors, 1 = errors, 2 = could
// not validate. Usage: node validate_gltf.js MODULE_DIR FILE
const fs = require('fs');
const path = require('path');

const [moduleDir, file] = process.argv.slice(2);
if (!moduleDir || !file) {
  console.error('usage: node validate_gltf.js MODULE_DIR FILE');
  process.exit(2);
}
const validator = require(path.join(moduleDir, 'gltf-validator'));
const full = path.resolve(file);

validator.validateBytes(new Uint8Array(fs.readFileSync(full)), {
  uri: path.basename(full),
  maxIssues: 1000,
  externalResourceFunction: (uri) => new Promise((resolve, reject) => {
    fs.readFile(path.resolve(path.dirname(full), decodeURIComponent(uri)),
                (err, data) => err ? reject(err.toString()) : resolve(new Uint8Array(data)));
  }),
}).then((report) => {
  const issues = report.issues;
  console.log(`validator ${validator.version()}: errors=${issues.numErrors} ` +
              `warnings=${issues.numWarnings} infos=${issues.numInfos} hints=${issues.numHints}`);
  for (const m of issues.messages) {
    const kind = ['error', 'warning', 'info', 'hint'][m.severity] || '?';
    if (m.severity <= 1) console.log(`${kind} ${m.code} at ${m.pointer || '-'}: ${m.message}`);
  }
  process.exit(issues.numErrors > 0 ? 1 : 0);
}, (err) => {
  console.error('cannot validate: ' + err);
  process.exit(2);
});
