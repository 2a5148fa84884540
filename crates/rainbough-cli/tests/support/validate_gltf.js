// Validates a glTF file with the Khronos glTF-Validator (npm package
// gltf-validator) and prints one JSON line: the counts of errors, warnings
// and infos and the first messages. Exit code 1 when there are errors.
const fs = require('fs');
const validator = require('gltf-validator');
const file = process.argv[2];
validator
  .validateBytes(new Uint8Array(fs.readFileSync(file)), { maxIssues: 100 })
  .then((r) => {
    const messages = r.issues.messages
      .slice(0, 10)
      .map((m) => `${m.code} ${m.pointer || ''} ${m.message}`);
    console.log(JSON.stringify({
      errors: r.issues.numErrors,
      warnings: r.issues.numWarnings,
      infos: r.issues.numInfos,
      messages,
    }));
    process.exit(r.issues.numErrors > 0 ? 1 : 0);
  })
  .catch((e) => {
    console.error(String(e));
    process.exit(2);
  });
