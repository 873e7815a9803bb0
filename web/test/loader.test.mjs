// MSQLoader in headless Chromium (Debian's chromium through playwright-core),
// on the example page (web/examples/index.html) served by serve.mjs:
//   - the page plays chicken (or the generated sample where ../shared/data is
//     absent) in its plain three.js scene, screenshot in
//     $MESHSEQ_WEB_TEST_DIR/example-NAME.png;
//   - the positions it shows, seeking and while playing, equal the native
//     decoder's (.native.pc2 from prepare.sh) bit for bit, and linear
//     interpolation between two frames is a + (b - a) w in float32;
//   - looping sample-long.msq (1600 frames, 100 GOFs) three times keeps the
//     page's memory (JS heap and ArrayBuffers after a GC, over CDP) at a few
//     GOFs: far below the decoded file;
//   - the package as `npm pack` makes it plays with its own decoder/, and the
//     loader served from another origin (a CDN) starts its workers through a
//     blob;
//   - damaged files (truncated, a flipped byte in the first or the last GOF,
//     not a .msq, missing) and a wrong decoder path give onError (or the
//     player's 'error' event) with the native decoder's one line, and no
//     uncaught exception.
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { after, before, test } from 'node:test';

import { chromium } from 'playwright-core';

import { readPc2 } from '../reference.js';
import { serve } from './serve.mjs';

const web = fileURLToPath(new URL('..', import.meta.url));
const dir = process.env.MESHSEQ_WEB_TEST_DIR;
const bin = process.env.MESHSEQ_BINARY;
const executablePath = process.env.MESHSEQ_CHROMIUM ?? '/usr/bin/chromium';
const name = fs.existsSync(path.join(dir, 'chicken.msq')) ? 'chicken' : 'sample';

// As browser.test.mjs: software WebGL (SwiftShader), no network.
const chromiumArgs = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

let server = null, context = null, profile = '';

before(async () => {
  server = await serve([['/data/', dir], ['/', web]]);
  profile = fs.mkdtempSync(path.join(os.tmpdir(), 'meshseq-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath, headless: true, args: chromiumArgs, viewport: { width: 960, height: 600 },
  });
});

after(async () => {
  await context?.close();
  await server?.close();
  if (profile) fs.rmSync(profile, { recursive: true, force: true });
});

// The example page playing /data/FILE; page errors and console errors collected.
async function openExample(file) {
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => {
    // A 404 the test asked for is logged by Chromium itself.
    if (m.type() === 'error' && !m.text().startsWith('Failed to load resource')) problems.push(`console: ${m.text()}`);
  });
  await page.goto(`${server.url}examples/index.html?msq=/data/${file}`);
  await page.waitForFunction(() => window.player || document.getElementById('error').textContent, null, { timeout: 60000 });
  const error = await page.locator('#error').textContent();
  assert.equal(error, '', `the example page: ${error}`);
  return { page, problems };
}

// Canvas pixels that differ from the example's background (0x202328).
async function drawnPixels(page) {
  return page.evaluate(() => {
    const c = document.querySelector('canvas');
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, t.width, t.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 0x20) + Math.abs(d[i + 1] - 0x23) + Math.abs(d[i + 2] - 0x28) > 24) ++n;
    return n;
  });
}

function arrayBuffer(file) {
  const b = fs.readFileSync(file);
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
}

function bitsOf(floats) {
  return Array.from(new Uint32Array(floats.buffer, floats.byteOffset, floats.length));
}

function assertBits(actual, expected, what) {
  const e = bitsOf(expected);
  assert.equal(actual.length, e.length, what);
  for (let i = 0; i < e.length; ++i) if (actual[i] !== e[i]) assert.fail(`${what}: float ${i}: 0x${actual[i].toString(16)} vs native 0x${e[i].toString(16)}`);
}

test(`the example page plays ${name}; the frames it shows equal the native decoder's bit for bit`, { timeout: 180000 }, async () => {
  const native = readPc2(arrayBuffer(path.join(dir, `${name}.native.pc2`)));
  const n = 3 * native.vertices;
  const frame = (k) => native.positions.subarray(k * n, (k + 1) * n);
  const { page, problems } = await openExample(`${name}.msq`);
  const info = await page.evaluate(() => ({ frames: player.frameCount, gofSize: player.header.gofSize, vertices: player.header.vertices }));
  assert.equal(info.frames, native.frames);
  assert.equal(info.vertices, native.vertices);

  // It plays: the frame shown advances, the canvas shows the mesh.
  const start = await page.evaluate(() => player.frame);
  await page.waitForFunction((s) => player.frame >= s + 5, start, { timeout: 30000 });
  // The screenshot at a fixed frame (web/examples/screenshot-chicken.png is one).
  await page.evaluate(async (k) => {
    player.pause();
    await player.seekFrame(k);
    await new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve)));
  }, Math.min(info.frames - 1, 120));
  assert.ok(await drawnPixels(page) > 2000, 'the canvas shows the mesh');
  const shot = path.join(dir, `example-${name}.png`);
  await page.screenshot({ path: shot });
  console.log(`screenshot: ${shot}`);

  // Seeks, discrete and linear (whole frames: the decoded bits unchanged).
  const T = info.gofSize, F = info.frames;
  const frames = [...new Set([0, 1, T - 1, T, T + 1, Math.floor(F / 2), F - 2, F - 1])];
  const seeks = await page.evaluate(async (frames) => {
    const THREE = await import('three');
    player.pause();
    const out = [];
    for (const interpolation of [THREE.InterpolateDiscrete, THREE.InterpolateLinear]) {
      player.interpolation = interpolation;
      for (const k of frames) {
        await player.seekFrame(k);
        const a = player.mesh.geometry.attributes.position.array;
        out.push({ k, interpolation, shown: player.frame, bits: Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length)) });
      }
    }
    return out;
  }, frames);
  for (const s of seeks) {
    assert.equal(s.shown, s.k);
    assertBits(s.bits, frame(s.k), `frame ${s.k} (interpolation ${s.interpolation})`);
  }

  // Linear between frames, across a GOF boundary too.
  const blends = await page.evaluate(async (at) => {
    const THREE = await import('three');
    player.interpolation = THREE.InterpolateLinear;
    const out = [];
    for (const [k, w] of at) {
      await player.seekFrame(k + w);
      const a = player.mesh.geometry.attributes.position.array;
      out.push({ k, w, bits: Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length)) });
    }
    return out;
  }, [[T - 1, 0.5], [3, 0.25]]);
  for (const { k, w, bits } of blends) {
    const a = frame(k), b = frame(k + 1);
    assertBits(bits, a.map((x, i) => x + (b[i] - x) * w), `frame ${k} + ${w}`);
  }

  // While playing (discrete, from frame 0, twice the speed): the frames the
  // 'frame' events report are the decoded ones.
  const played = await page.evaluate(async (count) => {
    const THREE = await import('three');
    player.interpolation = THREE.InterpolateDiscrete;
    player.playbackRate = 2;
    await player.seekFrame(0);
    const out = [];
    await new Promise((resolve) => {
      const onFrame = ({ frame }) => {
        const a = player.mesh.geometry.attributes.position.array;
        out.push({ k: frame, bits: Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length)) });
        if (out.length === count) {
          player.removeEventListener('frame', onFrame);
          resolve();
        }
      };
      player.addEventListener('frame', onFrame);
      player.play();
    });
    return out;
  }, 12);
  const seen = played.map((p) => p.k);
  assert.ok(seen.at(-1) > seen[0], `frames played: ${seen}`);
  for (const { k, bits } of played) assertBits(bits, frame(k), `frame ${k} while playing`);
  console.log(`${name}: seeks to frames ${frames.join(', ')} and frames ${seen.join(', ')} while playing equal the native decode`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('looping a 100-GOF file three times: memory stays at a few GOFs', { timeout: 240000 }, async () => {
  const { page, problems } = await openExample('sample-long.msq');
  const cdp = await context.newCDPSession(page);
  // Measured paused (decodes in flight land first), after two collections
  // (array buffers are freed by a task after the collection that found them).
  const heap = async () => {
    await page.evaluate(() => player.pause());
    await page.waitForTimeout(300);
    for (let i = 0; i < 2; ++i) {
      await cdp.send('HeapProfiler.collectGarbage');
      await page.waitForTimeout(100);
    }
    const h = await cdp.send('Runtime.getHeapUsage');
    await page.evaluate(() => player.play());
    return { js: h.usedSize, buffers: h.backingStorageSize, total: h.usedSize + h.backingStorageSize };
  };
  const info = await page.evaluate(() => {
    window.loops = 0;
    player.addEventListener('loop', () => { window.loops += 1; });
    // About four seconds a loop (playback waits when decoding cannot keep up).
    player.playbackRate = player.duration / 4;
    const { frames, gofCount, gofSize, vertices } = player.header;
    return { frames, gofs: gofCount, gofBytes: 12 * gofSize * vertices, fileBytes: 12 * frames * vertices };
  });
  const base = await heap();
  const samples = [];
  for (let loop = 1; loop <= 3; ++loop) {
    await page.waitForFunction((n) => window.loops >= n, loop, { timeout: 120000 });
    const h = await heap();
    const stats = await page.evaluate(() => player.stats);
    samples.push({ loop, ...h, stats });
  }
  const mb = (x) => (x / 1e6).toFixed(2);
  console.log(`sample-long: ${info.frames} frames, ${info.gofs} GOFs of ${mb(info.gofBytes)} MB decoded ` +
    `(${mb(info.fileBytes)} MB for the whole file); page memory after GC at load: JS ${mb(base.js)} MB + ArrayBuffers ${mb(base.buffers)} MB`);
  for (const s of samples) {
    console.log(`  after loop ${s.loop}: JS ${mb(s.js)} MB + ArrayBuffers ${mb(s.buffers)} MB; ` +
      `GOFs decoded ${s.stats.decodedGofs} (${s.stats.reusedBuffers} into a dropped GOF's array), held ${s.stats.cachedGofs} (at most ${s.stats.maxCachedGofs}), waits ${s.stats.waits}`);
  }
  const last = samples.at(-1);
  const lookahead = await page.evaluate(() => player.lookahead);
  assert.ok(last.stats.maxCachedGofs <= lookahead + 2, JSON.stringify(last.stats));
  assert.ok(last.stats.decodedGofs >= 3 * info.gofs, 'every GOF decoded again each loop');
  // The GOFs dropped give their arrays to the next decodes: all but the first
  // few (one per GOF the window holds and per decode in flight) reuse one.
  assert.ok(last.stats.reusedBuffers >= last.stats.decodedGofs - 2 * (lookahead + 2), JSON.stringify(last.stats));
  for (const s of samples) {
    // The same few GOFs held as at load, give or take the window's size;
    // never more after the third loop than after the first: nothing accumulates.
    assert.ok(s.total - base.total < (lookahead + 2) * info.gofBytes, `loop ${s.loop}: ${mb(s.total)} MB vs ${mb(base.total)} MB at load`);
  }
  assert.ok(last.total - samples[0].total < 2 * info.gofBytes, `grew ${mb(last.total - samples[0].total)} MB from loop 1 to 3`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the package as npm packs it plays a .msq with its own decoder (no setDecoderPath)', { timeout: 120000 }, async (t) => {
  const npm = spawnSync('npm', ['--version']);
  if (npm.status !== 0) return t.skip('npm not found (apt-get install npm)');
  // npm runs pack_decoder.mjs (prepack): the decoder is copied into three/decoder/ (gitignored).
  const packed = JSON.parse(execFileSync('npm', ['pack', '--json', '--pack-destination', dir], {
    cwd: path.join(web, 'three'), stdio: ['ignore', 'pipe', 'pipe'], encoding: 'utf8',
  }));
  const unpacked = path.join(dir, 'pkg');
  fs.rmSync(unpacked, { recursive: true, force: true });
  fs.mkdirSync(unpacked);
  execFileSync('tar', ['-xzf', path.join(dir, packed[0].filename), '-C', unpacked]);
  const manifest = JSON.parse(fs.readFileSync(path.join(unpacked, 'package', 'package.json'), 'utf8'));
  assert.equal(manifest.name, 'meshseq-three');
  assert.equal(manifest.private, false);
  assert.ok(manifest.peerDependencies.three);
  for (const f of ['MSQLoader.js', 'MSQPlayer.js', 'MSQWorker.js', 'README.md', 'decoder/msq.js', 'decoder/dist/msq_wasm.js',
    'decoder/dist/msq_wasm.wasm', 'decoder/dist/mt/msq_wasm_mt.mjs', 'decoder/dist/mt/msq_wasm_mt.worker.js',
    'decoder/dist/mt/msq_wasm_mt.wasm', 'decoder/dist/mt/package.json']) {
    assert.ok(fs.existsSync(path.join(unpacked, 'package', f)), `${f} in ${packed[0].filename}`);
  }
  // A page importing 'meshseq-three' from the unpacked package, as from node_modules.
  fs.writeFileSync(path.join(dir, 'pack.html'), `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,">
<script type="importmap">{ "imports": { "three": "/node_modules/three/build/three.module.js",
  "meshseq-three": "/data/pkg/package/MSQLoader.js" } }</script>
<script type="module">
import { MSQLoader } from 'meshseq-three';
new MSQLoader().load('/data/sample.msq', (p) => { window.result = { frames: p.frameCount, frame: p.frame }; },
  undefined, (e) => { window.result = { error: e.message }; });
</script>`);
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${server.url}data/pack.html`);
  const result = await (await page.waitForFunction(() => window.result, null, { timeout: 60000 })).jsonValue();
  const frames = readPc2(arrayBuffer(path.join(dir, 'sample.native.pc2'))).frames;
  assert.deepEqual(result, { frames, frame: 0 });
  console.log(`${packed[0].filename}: ${packed[0].entryCount} files, ${packed[0].size} bytes; plays sample.msq from its decoder/`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the loader served from another origin (a CDN): workers started through a blob, the decoder fetched with CORS', { timeout: 60000 }, async () => {
  const cdn = server.url.replace('127.0.0.1', 'localhost');
  fs.writeFileSync(path.join(dir, 'cdn.html'), `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,">
<script type="importmap">{ "imports": { "three": "${cdn}node_modules/three/build/three.module.js",
  "meshseq-three": "${cdn}three/MSQLoader.js" } }</script>
<script type="module">
import { MSQLoader } from 'meshseq-three';
new MSQLoader().setDecoderPath('${cdn}').load('/data/sample.msq', async (p) => {
  await p.seekFrame(p.frameCount - 1);  // a GOF decoded by the second worker too
  window.result = { frames: p.frameCount, frame: p.frame };
}, undefined, (e) => { window.result = { error: e.message }; });
</script>`);
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${server.url}data/cdn.html`);
  const result = await (await page.waitForFunction(() => window.result, null, { timeout: 60000 })).jsonValue();
  const frames = readPc2(arrayBuffer(path.join(dir, 'sample.native.pc2'))).frames;
  assert.deepEqual(result, { frames, frame: frames - 1 });
  const workers = page.workers().map((w) => w.url());
  assert.ok(workers.length > 0 && workers.every((u) => u.startsWith(`blob:${server.url.slice(0, -1)}`)), workers.join(' '));
  assert.deepEqual(problems, []);
  await page.close();
});

// The chunks of a .msq: [{ type, offset, length }] (docs/FORMAT.md).
function chunks(bytes) {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const out = [];
  for (let off = 12; off + 5 <= bytes.length;) {
    const type = String.fromCharCode(bytes[off]), length = dv.getUint32(off + 1, true);
    out.push({ type, offset: off, length });
    if (type === 'I') break;
    off += 9 + length;
  }
  return out;
}

// The native decoder's error line for FILE (run in its folder, so it names the file as the loader does).
function nativeError(file) {
  try {
    execFileSync(bin, ['decode', '-i', file, '-o', `${file}.pc2`, '-y'], { cwd: dir, stdio: 'pipe' });
  } catch (err) {
    return err.stderr.toString().trim().replace(/^meshseq: /, '');
  }
  assert.fail(`meshseq decode accepted ${file}`);
}

test('damaged files, a wrong decoder path: onError or the error event with the decoder\'s line, no uncaught exception', { timeout: 120000 }, async () => {
  const good = fs.readFileSync(path.join(dir, 'sample.msq'));
  const gofs = chunks(good).filter((c) => c.type === 'G');
  const flip = (offset) => {
    const b = Buffer.from(good);
    b[offset] ^= 0x10;
    return b;
  };
  const damaged = {
    'cut-200.msq': good.subarray(0, 200),
    'cut-half.msq': good.subarray(0, good.length >> 1),
    'cut-last.msq': good.subarray(0, good.length - 1),
    'flip-gof0.msq': flip(gofs[0].offset + 5 + (gofs[0].length >> 1)),
    'flip-header.msq': flip(12 + 5 + 4),
  };
  const lastGof = 'flip-last-gof.msq';
  for (const [file, bytes] of Object.entries(damaged)) fs.writeFileSync(path.join(dir, file), bytes);
  fs.writeFileSync(path.join(dir, lastGof), flip(gofs.at(-1).offset + 5 + (gofs.at(-1).length >> 1)));
  const expected = Object.fromEntries(Object.keys(damaged).map((f) => [f, nativeError(f)]));
  expected[lastGof] = nativeError(lastGof);

  const { page, problems } = await openExample('sample.msq');
  const results = await page.evaluate(async ({ files, lastGof }) => {
    const { MSQLoader } = await import('meshseq-three');
    const loader = new MSQLoader().setDecoderPath('../');
    const load = (l, url) => new Promise((resolve) => {
      l.load(url, (p) => resolve({ loaded: p.frameCount }), undefined, (e) => resolve({ name: e.name, message: e.message }));
    });
    const out = {};
    for (const f of files) out[f] = await load(loader, `/data/${f}`);
    out['sample.pc2'] = await load(loader, '/data/sample.pc2');
    out['missing.msq'] = await load(loader, '/data/missing.msq');
    out.empty = await loader.parseAsync(new ArrayBuffer(0), 'empty.msq').then(() => ({}), (e) => ({ message: e.message }));
    out.notBytes = await loader.parseAsync('abc').then(() => ({}), (e) => ({ message: e.message }));
    const lost = new MSQLoader().setDecoderPath('/nowhere/');
    out.decoderPath = await load(lost, '/data/sample.msq');
    lost.dispose();
    // The last GOF damaged: the file opens and plays until that GOF is needed.
    const player = await loader.loadAsync(`/data/${lastGof}`);
    const events = [];
    player.addEventListener('error', (e) => events.push(e.message));
    const seek = await player.seekFrame(player.frameCount - 1).then(() => 'shown', (e) => e.message);
    out[lastGof] = { seek, events, frame: player.frame };
    player.dispose();
    loader.dispose();
    return out;
  }, { files: Object.keys(damaged), lastGof });

  for (const f of Object.keys(damaged)) {
    assert.equal(results[f].name, 'MSQError', `${f}: ${JSON.stringify(results[f])}`);
    assert.equal(results[f].message, expected[f], f);
    console.log(`${f}: ${results[f].message}`);
  }
  assert.match(results['sample.pc2'].message, /^sample\.pc2: /);
  assert.match(results['missing.msq'].message, /404/);
  assert.match(results.empty.message, /^empty\.msq: /);
  assert.match(results.notBytes.message, /ArrayBuffer/);
  assert.match(results.decoderPath.message, /cannot load the meshseq decoder .*\/nowhere\/msq\.js/);
  assert.equal(results[lastGof].seek, expected[lastGof]);
  assert.deepEqual(results[lastGof].events, [expected[lastGof]]);
  for (const k of ['sample.pc2', 'missing.msq', 'empty', 'notBytes', 'decoderPath']) console.log(`${k}: ${results[k].message}`);
  console.log(`${lastGof}: seek to the last frame: ${results[lastGof].seek}`);
  for (const f of [...Object.keys(damaged), lastGof]) fs.rmSync(path.join(dir, f));
  assert.deepEqual(problems, []);
  await page.close();
});
