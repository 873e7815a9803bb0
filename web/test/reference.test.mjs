// The originals' readers of the viewer (reference.js) against meshseq's own
// conversions of the generated sample: .pc2, .mdd and an OBJ folder read in
// JavaScript give the same float bits (the .glb path needs three.js's
// GLTFLoader and a DOM-like environment: browser.test.mjs covers it).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import { naturalCompare, readMdd, readPc2, readReference } from '../reference.js';

const dir = process.env.MESHSEQ_WEB_TEST_DIR;

function arrayBuffer(file) {
  const b = fs.readFileSync(file);
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
}

function sameBits(a, b) {
  assert.equal(a.length, b.length);
  const x = new Uint32Array(a.buffer, a.byteOffset, a.length), y = new Uint32Array(b.buffer, b.byteOffset, b.length);
  for (let i = 0; i < x.length; ++i) if (x[i] !== y[i]) assert.fail(`float ${i}: ${a[i]} vs ${b[i]}`);
}

test('pc2, mdd and an OBJ folder read the same frames', async (t) => {
  if (!dir || !fs.existsSync(path.join(dir, 'sample.mdd'))) return t.skip('run web/test/prepare.sh');
  const pc2 = readPc2(arrayBuffer(path.join(dir, 'sample.pc2')));
  assert.equal(pc2.frames, 100);
  const mdd = readMdd(arrayBuffer(path.join(dir, 'sample.mdd')));
  assert.equal(mdd.vertices, pc2.vertices);
  sameBits(mdd.positions, pc2.positions);
  const objDir = path.join(dir, 'sample-obj');
  // Shuffled on purpose: the reader sorts by natural name order.
  const files = fs.readdirSync(objDir).reverse().map((name) => ({ name, buffer: arrayBuffer(path.join(objDir, name)) }));
  const obj = await readReference(files);
  assert.equal(obj.frames, pc2.frames);
  sameBits(obj.positions, pc2.positions);
});

test('damaged originals are refused with the file named', () => {
  const pc2 = new ArrayBuffer(40);
  assert.throws(() => readPc2(pc2, 'x.pc2'), /x\.pc2: not a PC2 file/);
  const good = new Uint8Array(32 + 12);
  good.set(new TextEncoder().encode('POINTCACHE2\0'));
  const dv = new DataView(good.buffer);
  dv.setInt32(12, 1, true);
  dv.setInt32(16, 1, true);
  dv.setInt32(28, 2, true);  // claims 2 frames, holds 1
  assert.throws(() => readPc2(good.buffer, 'short.pc2'), /short\.pc2: size 44, the header implies 56/);
  assert.throws(() => readMdd(new ArrayBuffer(30), 'm.mdd'), /m\.mdd/);
});

test('natural order', () => {
  const names = ['f_10.obj', 'f_2.obj', 'f_1.obj', 'g.obj', 'f_02.obj'];
  assert.deepEqual([...names].sort(naturalCompare), ['f_1.obj', 'f_2.obj', 'f_02.obj', 'f_10.obj', 'g.obj']);
});
