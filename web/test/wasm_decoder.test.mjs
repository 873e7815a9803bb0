// The WASM decoder (web/msq.js over web/dist) against the native one: every
// position bit for bit, on the generated sample and on chicken (both profiles); the header;
// damaged files (also swept through the C API under msq.js); and the JavaScript KG error
// against `meshseq eval`.
// Files come from prepare.sh in $MESHSEQ_WEB_TEST_DIR (ctest fixture web_data).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import { MsqError, MsqFile } from '../msq.js';
import { ErrorAccumulator } from '../metrics.js';
import { readPc2 } from '../reference.js';

const dir = process.env.MESHSEQ_WEB_TEST_DIR;
const bin = process.env.MESHSEQ_BINARY;
const dataDir = process.env.MESHSEQ_DATA_DIR ?? '';

function arrayBuffer(file) {
  const b = fs.readFileSync(file);
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
}

// Decodes every GOF in order into one Float32Array (frames x V x 3).
function decodeAll(file) {
  const { frames, vertices, gofCount } = file.header;
  const out = new Float32Array(frames * 3 * vertices);
  for (let g = 0; g < gofCount; ++g) {
    const gof = file.decodeGof(g);
    assert.equal(gof.first, g * file.header.gofSize);
    out.set(gof.positions, gof.first * 3 * vertices);
  }
  return out;
}

function assertSameBits(actual, expected, vertices, what) {
  assert.equal(actual.length, expected.length, `${what}: float count`);
  const a = new Uint32Array(actual.buffer, actual.byteOffset, actual.length);
  const e = new Uint32Array(expected.buffer, expected.byteOffset, expected.length);
  for (let i = 0; i < a.length; ++i) {
    if (a[i] !== e[i]) {
      const frame = Math.floor(i / (3 * vertices)), vertex = Math.floor((i % (3 * vertices)) / 3);
      assert.fail(`${what}: frame ${frame}, vertex ${vertex}, coordinate ${i % 3}: WASM ${actual[i]} ` +
        `(0x${a[i].toString(16)}) vs native ${expected[i]} (0x${e[i].toString(16)})`);
    }
  }
}

function need(t, file, why) {
  if (!dir || !fs.existsSync(path.join(dir, file))) {
    t.skip(`${file} not prepared (${why})`);
    return false;
  }
  return true;
}

// Both variants of the decoder (scripts/build_wasm.sh): Node takes the
// threaded one by default, { threads: false } the one-thread one.
for (const [variant, threads] of [['threads', undefined], ['one thread', false]]) {
for (const name of ['sample', 'chicken', 'sample-paper', 'chicken-paper']) {
  const why = name.startsWith('chicken') ? `needs ${dataDir}/chicken` : 'run web/test/prepare.sh';
  test(`${name} (${variant}): WASM positions equal the native decoder's bit for bit`, async (t) => {
    if (!need(t, `${name}.msq`, why)) return;
    const file = await MsqFile.open(arrayBuffer(path.join(dir, `${name}.msq`)), { name: `${name}.msq`, threads });
    try {
      if (threads === false) assert.equal(file.threads, 1);
      else assert.ok(file.threads >= 2, `the threaded decoder (${file.threads} threads)`);
      const native = readPc2(arrayBuffer(path.join(dir, `${name}.native.pc2`)));
      assert.equal(file.header.frames, native.frames);
      assert.equal(file.header.vertices, native.vertices);
      assertSameBits(decodeAll(file), native.positions, native.vertices, name);
    } finally {
      file.close();
    }
  });
}
}

test('sample: header and faces match meshseq info', async (t) => {
  if (!need(t, 'sample.msq', 'run web/test/prepare.sh')) return;
  const msq = path.join(dir, 'sample.msq');
  const info = JSON.parse(execFileSync(bin, ['info', '-i', msq, '--json'], { encoding: 'utf8' }));
  const file = await MsqFile.open(arrayBuffer(msq));
  try {
    assert.equal(file.header.frames, info.frames);
    assert.equal(file.header.vertices, info.vertices);
    assert.equal(file.header.faces, info.faces);
    assert.equal(file.header.bytes, info.bytes);
    assert.equal(file.header.gofCount, Math.ceil(info.frames / file.header.gofSize));
    assert.ok(Math.abs(file.header.bpvf - info.bpvf) < 1e-9);
    const faces = file.faces();
    assert.equal(faces.length, 3 * info.faces);
    assert.ok(faces.every((v) => v < info.vertices));
  } finally {
    file.close();
  }
});

test('sample: GOFs decode the same in any order', async (t) => {
  if (!need(t, 'sample.msq', 'run web/test/prepare.sh')) return;
  const bytes = arrayBuffer(path.join(dir, 'sample.msq'));
  const inOrder = await MsqFile.open(bytes);
  const shuffled = await MsqFile.open(bytes);
  try {
    const expected = decodeAll(inOrder);
    const n = 3 * inOrder.header.vertices;
    for (const g of [...Array(inOrder.header.gofCount).keys()].reverse()) {
      const gof = shuffled.decodeGof(g);
      assertSameBits(gof.positions, expected.subarray(gof.first * n, (gof.first + gof.frames) * n), inOrder.header.vertices,
        `GOF ${g} decoded out of order`);
    }
  } finally {
    inOrder.close();
    shuffled.close();
  }
});

test('sample: decodeGof into a reused array fills a view of it with the same bits', async (t) => {
  if (!need(t, 'sample.msq', 'run web/test/prepare.sh')) return;
  const file = await MsqFile.open(arrayBuffer(path.join(dir, 'sample.msq')));
  try {
    const n = 3 * file.header.vertices;
    const into = new Float32Array(file.header.gofSize * n + 5);
    const small = new Float32Array(n);
    for (let g = 0; g < file.header.gofCount; ++g) {
      const fresh = file.decodeGof(g);
      const reused = file.decodeGof(g, { into });
      assert.equal(reused.positions.buffer, into.buffer, `GOF ${g}: a view of the array given`);
      assert.equal(reused.positions.length, fresh.frames * n);
      assertSameBits(reused.positions, fresh.positions, file.header.vertices, `GOF ${g} into a reused array`);
      // Too small (or not a Float32Array): a new array, as without the option.
      const copied = file.decodeGof(g, { into: fresh.frames > 1 ? small : new Float64Array(fresh.frames * n) });
      assert.notEqual(copied.positions.buffer, small.buffer);
      assertSameBits(copied.positions, fresh.positions, file.header.vertices, `GOF ${g}, array too small`);
    }
  } finally {
    file.close();
  }
});

test('damaged files are refused with a message, never a crash', async (t) => {
  if (!need(t, 'sample.msq', 'run web/test/prepare.sh')) return;
  const good = new Uint8Array(arrayBuffer(path.join(dir, 'sample.msq')));
  const cuts = [0, 1, 11, 12, 40, 100, good.length >> 1, good.length - 13, good.length - 1];
  for (const n of cuts) {
    await assert.rejects(MsqFile.open(good.slice(0, n), { name: 'cut.msq' }), (err) => {
      assert.ok(err instanceof MsqError, `cut at ${n}: ${err}`);
      assert.match(err.message, /^cut\.msq/);
      return true;
    });
  }
  // A flipped byte inside a GOF chunk: open succeeds (index intact), the GOF's CRC fails.
  const damaged = good.slice();
  damaged[good.length >> 1] ^= 0x40;
  let file = null;
  try {
    file = await MsqFile.open(damaged, { name: 'flip.msq' });
  } catch (err) {
    assert.ok(err instanceof MsqError);  // the flip landed in the index or connectivity
    return;
  }
  try {
    assert.throws(() => { for (let g = 0; g < file.header.gofCount; ++g) file.decodeGof(g); }, MsqError);
    assert.throws(() => file.decodeGof(file.header.gofCount), /GOF/);
  } finally {
    file.close();
  }
  assert.throws(() => file.decodeGof(0), /closed/);
});

// The C API under msq.js (meshseq_c.h's msq_decoder_*): a sweep of cuts and
// flipped bytes, each an MsqError naming the file (never a WASM trap), and
// the module still decodes the good file bit for bit afterwards, its heap no
// larger than a few files' worth (failed opens free what they took).
test('the C API under msq.js: every damage an MsqError, the module intact', async (t) => {
  if (!need(t, 'sample.msq', 'run web/test/prepare.sh')) return;
  const good = new Uint8Array(arrayBuffer(path.join(dir, 'sample.msq')));
  const reference = await MsqFile.open(good, { name: 'good.msq' });
  const expected = decodeAll(reference);
  reference.close();
  const heapBefore = reference.m.HEAPU8.length;
  let refused = 0, decodedGofs = 0, failedGofs = 0;
  const step = Math.max(1, Math.floor(good.length / 200));
  for (let i = 0; i < good.length; i += step) {
    for (const bytes of [good.slice(0, i), (() => { const b = good.slice(); b[i] ^= 0xA5; return b; })()]) {
      let file;
      try {
        file = await MsqFile.open(bytes, { name: 'bad.msq' });
      } catch (err) {
        assert.ok(err instanceof MsqError, `at ${i}: ${err}`);
        assert.match(err.message, /^bad\.msq: /);
        ++refused;
        continue;
      }
      try {
        for (let g = 0; g < file.header.gofCount; ++g) {
          try {
            const { positions } = file.decodeGof(g);
            assert.ok(positions.every(Number.isFinite), `at ${i}: GOF ${g} holds a coordinate that is not finite`);
            ++decodedGofs;
          } catch (err) {
            assert.ok(err instanceof MsqError, `at ${i}, GOF ${g}: ${err}`);
            assert.match(err.message, /^bad\.msq: /);
            ++failedGofs;
          }
        }
      } finally {
        file.close();
      }
    }
  }
  assert.ok(refused > 100 && failedGofs > 0, `refused ${refused}, GOFs failed ${failedGofs}, decoded ${decodedGofs}`);
  const again = await MsqFile.open(good, { name: 'good.msq' });
  try {
    assertSameBits(decodeAll(again), expected, again.header.vertices, 'after the damaged files');
  } finally {
    again.close();
  }
  assert.ok(again.m.HEAPU8.length <= Math.max(heapBefore, 64 << 20), `WASM heap grew to ${again.m.HEAPU8.length} bytes`);
});

test('chicken: the KG error computed in JavaScript equals meshseq eval', async (t) => {
  if (!need(t, 'chicken.msq', `needs ${dataDir}/chicken`)) return;
  const evalJson = JSON.parse(fs.readFileSync(path.join(dir, 'chicken.eval.json'), 'utf8'));
  const ref = readPc2(arrayBuffer(path.join(dataDir, 'chicken', 'chicken.pc2')));
  const file = await MsqFile.open(arrayBuffer(path.join(dir, 'chicken.msq')));
  try {
    const decoded = decodeAll(file);
    const acc = new ErrorAccumulator(ref.vertices);
    const n = 3 * ref.vertices;
    for (let k = 0; k < ref.frames; ++k) acc.addFrame(ref.positions.subarray(k * n, (k + 1) * n), decoded.subarray(k * n, (k + 1) * n));
    const m = acc.result();
    assert.equal(m.frames, evalJson.frames);
    // Same summation order as metrics.cpp: equal to the last bits in practice.
    assert.ok(Math.abs(m.kgErrorPercent - evalJson.kg_error_percent) <= 1e-12 * evalJson.kg_error_percent,
      `KG ${m.kgErrorPercent} vs eval ${evalJson.kg_error_percent}`);
    assert.equal(m.kgErrorPercent.toPrecision(6), evalJson.kg_error_percent.toPrecision(6));
    assert.ok(Math.abs(m.rmse - evalJson.rmse) <= 1e-12 * evalJson.rmse);
    assert.equal(m.maxAbsError, evalJson.max_abs_error);
  } finally {
    file.close();
  }
});
