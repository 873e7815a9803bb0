// npm pack / publish (prepack): copies the decoder into decoder/, the
// loader's default decoder path: web/msq.js and the WASM build in web/dist
// (scripts/build_wasm.sh: one thread, and threads in dist/mt/), laid out as
// msq.js expects (dist/ beside it).
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';

const web = new URL('../', import.meta.url);
const out = new URL('./decoder/', import.meta.url);
const files = ['msq.js', 'dist/msq_wasm.js', 'dist/msq_wasm.wasm', 'dist/mt/msq_wasm_mt.mjs',
  'dist/mt/msq_wasm_mt.worker.js', 'dist/mt/msq_wasm_mt.wasm', 'dist/mt/package.json'];
for (const f of files) {
  const from = new URL(f, web);
  if (!fs.existsSync(from)) {
    console.error(`pack_decoder: ${fileURLToPath(from)} is missing (build the WASM decoder: scripts/build_wasm.sh)`);
    process.exit(1);
  }
}
fs.rmSync(out, { recursive: true, force: true });
for (const f of files) {
  const to = new URL(f, out);
  fs.mkdirSync(new URL('./', to), { recursive: true });
  fs.copyFileSync(new URL(f, web), to);
}
process.stderr.write(`pack_decoder: ${files.join(', ')} -> ${fileURLToPath(out)}\n`);  // stdout is npm pack --json's
