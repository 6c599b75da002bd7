// Validates a glTF 2.0 file with the Khronos glTF-Validator (npm package
// gltf-validator, installed under tests/js by .ci/run or by the test that
// calls this) and prints the report's issue counts and messages as JSON.
// Usage: node tests/gltf_validate.mjs FILE.glb
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

const require = createRequire(new URL('./js/validate.cjs', import.meta.url));
const validator = require('gltf-validator');
const file = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(readFileSync(file)));
const { numErrors, numWarnings, numInfos, messages } = report.issues;
console.log(JSON.stringify({ numErrors, numWarnings, numInfos, messages }));
