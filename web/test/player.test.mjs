// MSQPlayer (three/MSQPlayer.js) in Node, on the real WASM decoder (msq.js)
// called in-process where the browser uses MSQLoader's workers: the frames
// it shows equal the native decoder's bit for bit; linear interpolation
// blends as documented; playback waits for GOFs rather than skipping (also
// after a long delta), loops,
// plays backwards, finishes; the GOFs held stay within the window while a
// 100-GOF file loops; a damaged GOF is an 'error' event and a rejected seek,
// never an exception. Files from prepare.sh ($MESHSEQ_WEB_TEST_DIR).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import { InterpolateDiscrete, InterpolateLinear } from 'three';

import { MsqFile } from '../msq.js';
import { readPc2 } from '../reference.js';
import { MSQPlayer } from '../three/MSQPlayer.js';

const dir = process.env.MESHSEQ_WEB_TEST_DIR;

function arrayBuffer(file) {
  const b = fs.readFileSync(file);
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
}

function need(t, file) {
  if (!dir || !fs.existsSync(path.join(dir, file))) {
    t.skip(`${file} not prepared (run web/test/prepare.sh)`);
    return false;
  }
  return true;
}

// The decoder interface MSQLoader's pool gives, on an MsqFile in this thread:
// results arrive asynchronously (a macrotask later), as from a worker.
function localDecoder(file) {
  const log = { requests: [], cancelled: 0, closed: false };
  return {
    log,
    decode(g) {
      log.requests.push(g);
      let cancelled = false;
      const promise = new Promise((resolve, reject) => {
        setImmediate(() => {
          if (cancelled) return reject(new Error('cancelled'));
          try {
            resolve({ ...file.decodeGof(g), ms: 0 });
          } catch (err) {
            reject(err);
          }
        });
      });
      return { promise, cancel: () => { cancelled = true; log.cancelled += 1; } };
    },
    close() {
      log.closed = true;
      file.close();
    },
  };
}

async function open(name, bytes = arrayBuffer(path.join(dir, name))) {
  const file = await MsqFile.open(bytes, { name });
  const decoder = localDecoder(file);
  const player = new MSQPlayer(decoder, file.header, file.faces(), { name });
  return { player, decoder, file };
}

const settle = () => new Promise((resolve) => setImmediate(resolve));

function shown(player) {
  return player.mesh.geometry.attributes.position.array;
}

function assertSameBits(actual, expected, what) {
  assert.equal(actual.length, expected.length, what);
  const a = new Uint32Array(actual.buffer, actual.byteOffset, actual.length);
  const e = new Uint32Array(expected.buffer, expected.byteOffset, expected.length);
  for (let i = 0; i < a.length; ++i) {
    if (a[i] !== e[i]) assert.fail(`${what}: float ${i}: ${actual[i]} vs ${expected[i]}`);
  }
}

test('every frame shown equals the native decoder\'s, both interpolations, seeking by frame and by time', async (t) => {
  if (!need(t, 'sample.msq')) return;
  const native = readPc2(arrayBuffer(path.join(dir, 'sample.native.pc2')));
  const { player } = await open('sample.msq');
  const n = 3 * native.vertices;
  const frame = (k) => native.positions.subarray(k * n, (k + 1) * n);
  assert.equal(player.frameCount, native.frames);
  for (const interpolation of [InterpolateDiscrete, InterpolateLinear]) {
    player.interpolation = interpolation;
    for (let k = 0; k < native.frames; ++k) {
      await player.seekFrame(k);
      assertSameBits(shown(player), frame(k), `frame ${k}`);
      await player.seek(k / player.frameRate);  // k / r * r need not be k: the playhead snaps
      assert.equal(player.frame, k);
      assertSameBits(shown(player), frame(k), `time of frame ${k}`);
    }
  }
  // Linear: frame k + w is a + (b - a) w in double, stored in float32; the
  // last frame is held. Discrete: frame floor(k + w).
  const T = player.header.gofSize;
  for (const [k, w] of [[0, 0.5], [T - 1, 0.25], [T, 0.75], [native.frames - 2, 0.5]]) {
    player.interpolation = InterpolateLinear;
    await player.seekFrame(k + w);
    const a = frame(k), b = frame(k + 1);
    const expected = a.map((x, i) => x + (b[i] - x) * w);
    assertSameBits(shown(player), expected, `frame ${k} + ${w}`);
    player.interpolation = InterpolateDiscrete;
    await player.seekFrame(k + w);
    assertSameBits(shown(player), a, `frame ${k} + ${w}, discrete`);
  }
  player.interpolation = InterpolateLinear;
  await player.seekFrame(native.frames - 1 + 0.5);  // clamped to the last frame
  assertSameBits(shown(player), frame(native.frames - 1), 'last frame');
  assert.ok(player.mesh.geometry.attributes.normal, 'normals computed');
  assert.ok(player.mesh.geometry.boundingSphere.radius > 0);
  player.dispose();
});

test('playing a 100-GOF file: every frame in order, no skip, three loops, at most lookahead + 2 GOFs held', async (t) => {
  if (!need(t, 'sample-long.msq')) return;
  const { player, decoder } = await open('sample-long.msq');
  const { frames, gofCount } = player.header;
  assert.ok(gofCount >= 100, `${gofCount} GOFs`);
  player.interpolation = InterpolateDiscrete;
  await player.seekFrame(0);
  const seen = [];
  let loops = 0, maxHeld = 0;
  player.addEventListener('frame', (e) => seen.push(e.frame));
  player.addEventListener('loop', () => { loops += 1; });
  player.play();
  // Eight frames per update, the decoder's results every eight updates (four
  // GOFs, more than the look-ahead): playback has to wait.
  for (let step = 0; loops < 3; ++step) {
    assert.ok(step < 4 * frames, 'playback stalled');
    player.update(8 / player.frameRate);
    maxHeld = Math.max(maxHeld, player.stats.cachedGofs + player.stats.pendingGofs);
    if (step % 8 === 0) await settle();
  }
  const stats = player.stats;
  assert.ok(stats.maxCachedGofs <= player.lookahead + 2, JSON.stringify(stats));
  assert.ok(maxHeld <= player.lookahead + 2, `held ${maxHeld}`);
  assert.ok(stats.decodedGofs >= 3 * gofCount, `decoded ${stats.decodedGofs}`);
  assert.ok(stats.waits > 0, 'the test made playback wait');
  // Frames shown: forward by at most the 8 asked for (less where playback
  // waited at the end of the decoded GOFs), so no GOF is skipped.
  const gofsShown = new Set();
  for (let i = 1; i < seen.length; ++i) {
    const step = (seen[i] - seen[i - 1] + frames) % frames;
    assert.ok(step >= 1 && step <= 8, `frame ${seen[i - 1]} then ${seen[i]}`);
    gofsShown.add(Math.floor(seen[i] / player.header.gofSize));
  }
  assert.equal(gofsShown.size, gofCount);
  console.log(`sample-long: ${frames} frames, ${gofCount} GOFs, 3 loops: ${JSON.stringify(stats)}, ` +
    `${decoder.log.requests.length} decode requests, ${decoder.log.cancelled} cancelled`);
  player.dispose();
  assert.equal(decoder.log.closed, true);
});

test('backwards, a long delta, without loop and the finished event', async (t) => {
  if (!need(t, 'sample-long.msq')) return;
  const { player, decoder } = await open('sample-long.msq');
  const { frames, gofSize } = player.header;
  player.interpolation = InterpolateDiscrete;
  await player.seekFrame(5 * gofSize + 3);
  // Backwards: the window is the GOFs before the playhead's.
  player.playbackRate = -1;
  decoder.log.requests.length = 0;
  player.update(1 / player.frameRate);
  assert.equal(player.frame, 5 * gofSize + 3, 'paused: no move');
  player.play();
  await player.seekFrame(5 * gofSize);
  player.update(1 / player.frameRate);  // GOF 4 is not decoded yet: waits
  assert.equal(player.waiting, true);
  await settle();
  player.update(1 / player.frameRate);
  assert.equal(player.frame, 5 * gofSize - 1);
  assert.ok(decoder.log.requests.includes(3), `requested ${decoder.log.requests}`);
  // A delta far beyond the decoded GOFs (as after a hidden tab) goes no
  // further than they reach: no GOF is skipped.
  player.playbackRate = 1;
  decoder.log.requests.length = 0;
  const from = player.frame;
  for (let i = 0; i < 12; ++i) {
    const before = player.frame;
    player.update((40 * gofSize) / player.frameRate);
    assert.ok(player.frame - before <= (player.lookahead + 1) * gofSize, `${before} -> ${player.frame}`);
    await settle();
  }
  const reached = player.frame;
  assert.ok(reached > from + 4 * gofSize, `${from} -> ${reached}`);
  for (let g = Math.floor(from / gofSize) + 1; g <= Math.floor(reached / gofSize); ++g) {
    assert.ok(decoder.log.requests.includes(g), `GOF ${g} decoded on the way`);
  }
  // No loop: stops on the last frame with 'finished'; play() starts over.
  player.loop = false;
  let finished = 0;
  player.addEventListener('finished', () => { finished += 1; });
  await player.seekFrame(frames - 2);
  player.play();
  for (let i = 0; i < 5; ++i) {
    player.update(1 / player.frameRate);
    await settle();
  }
  assert.equal(finished, 1);
  assert.equal(player.playing, false);
  assert.equal(player.frame, frames - 1);
  player.play();
  await settle();
  player.update(0);
  assert.equal(player.frame, 0);
  player.stop();
  assert.equal(player.playing, false);
  player.dispose();
  await assert.rejects(player.seekFrame(0), /disposed/);
});

test('a trajectory KLT file (one window): every frame shown equals the native decoder\'s', async (t) => {
  if (!need(t, 'sample-klt.msq')) return;
  const native = readPc2(arrayBuffer(path.join(dir, 'sample-klt.native.pc2')));
  const { player } = await open('sample-klt.msq');
  const n = 3 * native.vertices;
  assert.equal(player.frameCount, native.frames);
  player.interpolation = InterpolateDiscrete;
  for (let k = 0; k < native.frames; k += 7) {
    await player.seekFrame(k);
    assertSameBits(shown(player), native.positions.subarray(k * n, (k + 1) * n), `KLT frame ${k}`);
  }
  player.dispose();
});

test('a damaged GOF: an error event with the decoder\'s message, the seek rejected, other GOFs still play', async (t) => {
  if (!need(t, 'sample.msq')) return;
  const good = new Uint8Array(arrayBuffer(path.join(dir, 'sample.msq')));
  // Walk the chunks to the last GOF's and flip a byte in its payload.
  const dv = new DataView(good.buffer);
  const gofs = [];
  for (let off = 12; off < good.length - 12;) {
    const type = String.fromCharCode(good[off]), n = dv.getUint32(off + 1, true);
    if (type === 'G') gofs.push(off);
    if (type === 'I') break;
    off += 9 + n;
  }
  const damaged = good.slice();
  damaged[gofs.at(-1) + 20] ^= 0x10;
  const { player } = await open('flip.msq', damaged.buffer);
  const last = gofs.length - 1;
  const errors = [];
  player.addEventListener('error', (e) => errors.push(e));
  await player.seekFrame(0);
  await assert.rejects(player.seekFrame(player.frameCount - 1), (err) => {
    assert.match(err.message, /^flip\.msq: /);
    return true;
  });
  assert.equal(errors.length, 1);
  assert.equal(errors[0].gof, last);
  assert.match(errors[0].message, /^flip\.msq: /);
  // Playing into the damaged GOF stops there, once.
  await player.seekFrame(last * player.header.gofSize - 2);
  player.play();
  for (let i = 0; i < 6; ++i) {
    player.update(1 / player.frameRate);
    await settle();
  }
  assert.equal(player.playing, false);
  assert.equal(player.frame, last * player.header.gofSize - 1);
  assert.equal(errors.length, 1);
  await player.seekFrame(3);
  assert.equal(player.frame, 3);
  player.dispose();
});
