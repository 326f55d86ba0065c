// Runs the Khronos glTF-Validator on each file given and prints one JSON
// line per file: {"file", "numErrors", "numWarnings", "errors": [codes]}.
import validator from 'gltf-validator';
import fs from 'node:fs';
import path from 'node:path';

for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(dir, decodeURIComponent(uri)), (err, data) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
  });
  const errors = report.issues.messages
    .filter((m) => m.severity === 0)
    .map((m) => `${m.code} ${m.pointer ?? ''}`);
  console.log(JSON.stringify({
    file,
    numErrors: report.issues.numErrors,
    numWarnings: report.issues.numWarnings,
    errors,
  }));
}
