// node tile_pc2.mjs IN.pc2 OUT.pc2 N: OUT plays IN's frames N times over (a
// long file made from a short one, for the loader's memory test).
import fs from 'node:fs';

const [input, output, times] = process.argv.slice(2);
const n = Number(times);
const bytes = fs.readFileSync(input);
if (bytes.length < 32 || bytes.toString('latin1', 0, 12) !== 'POINTCACHE2\0' || !(n >= 1)) {
  console.error('usage: node tile_pc2.mjs IN.pc2 OUT.pc2 N (IN a PC2 file, N >= 1)');
  process.exit(2);
}
const header = Buffer.from(bytes.subarray(0, 32));
header.writeInt32LE(header.readInt32LE(28) * n, 28);  // the frame count
const fd = fs.openSync(output, 'w');
fs.writeSync(fd, header);
for (let i = 0; i < n; ++i) fs.writeSync(fd, bytes.subarray(32));
fs.closeSync(fd);
