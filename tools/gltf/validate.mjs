// Validates glTF/GLB files with the Khronos glTF validator (npm `gltf-validator`) and exits
// non-zero when any file has an error or a warning (infos and hints are printed, not counted).
// Usage: node validate.mjs FILE.glb [FILE.glb ...]
import { readFile } from 'node:fs/promises';
import { validateBytes } from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate.mjs FILE.glb [FILE.glb ...]');
  process.exit(2);
}
let bad = 0;
for (const file of files) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validateBytes(bytes, { maxIssues: 0 });
  const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
  console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints`);
  for (const m of messages) {
    const severity = ['error', 'warning', 'info', 'hint'][m.severity] ?? m.severity;
    console.log(`  ${severity} ${m.code} at ${m.pointer ?? '-'}: ${m.message}`);
  }
  if (numErrors > 0 || numWarnings > 0) bad += 1;
}
process.exit(bad > 0 ? 1 : 0);
