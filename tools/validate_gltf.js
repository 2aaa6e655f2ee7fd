// Validate a glTF/GLB file with the Khronos glTF validator; print its JSON report.
// Usage: node tools/validate_gltf.js FILE   (gltf-validator resolved through NODE_PATH)
const fs = require("fs");
const validator = require("gltf-validator");
const file = process.argv[2];
const data = new Uint8Array(fs.readFileSync(file));
validator
  .validateBytes(data, { maxIssues: 200 })
  .then((report) => {
    console.log(JSON.stringify(report, null, 1));
    process.exit(report.issues.numErrors > 0 ? 1 : 0);
  })
  .catch((error) => {
    console.error("validation failed:", error);
    process.exit(2);
  });
