// Runs the Khronos glTF validator on a file: prints the issue summary, exits 1 on any error.
// Usage: node validate_gltf.js VALIDATOR_MODULE_DIR FILE.glb
const fs = require('fs');
const validator = require(process.argv[2]);
const bytes = new Uint8Array(fs.readFileSync(process.argv[3]));
validator.validateBytes(bytes).then((report) => {
  const issues = report.issues;
  console.log(JSON.stringify({numErrors: issues.numErrors, numWarnings: issues.numWarnings,
                              messages: issues.messages}));
  process.exit(issues.numErrors > 0 ? 1 : 0);
}, (error) => {
  console.error(error);
  process.exit(2);
});
