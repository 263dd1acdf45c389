// Validates each .glb/.gltf given on the command line with the Khronos glTF validator; exits 1 on any error.
const fs = require('fs');
const validator = require('gltf-validator');
(async () => {
  let failed = 0;
  for (const f of process.argv.slice(2)) {
    const r = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)), { uri: f, maxIssues: 50 });
    const i = r.issues;
    console.log(`${f}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints`);
    for (const m of i.messages) console.log(`  [${m.severity}] ${m.code}: ${m.message} ${m.pointer || ''}`);
    if (i.numErrors > 0) failed++;
  }
  console.log(`${process.argv.length - 2} glTF files validated, ${failed} with errors`);
  process.exit(failed ? 1 : 0);
})();
