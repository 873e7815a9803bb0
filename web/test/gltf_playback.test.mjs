// meshseq's glTF basis files played by three.js in headless Chromium
// (Debian's chromium driven by playwright-core): GLTFLoader with
// MeshoptDecoder loads each file, AnimationMixer plays it, and the positions
// three.js computes at every frame's time (morph targets at the sampled
// influences, the node transforms: KHR_mesh_quantization's dequantization and
// the frame ranges' visibility) must equal meshseq's own evaluation of the
// file (`meshseq convert` to PC2, the reader `eval` uses) within float
// tolerance. Files: the generated sample (100 frames) in the three
// --gltf-compression modes and in four frame ranges, and where
// ../shared/data is present chicken at KG 0.2 % (one range and four). The
// chicken frame is saved as $MESHSEQ_WEB_TEST_DIR/gltf-chicken.png (the
// README's picture). run.sh skips this where chromium or node_modules are
// missing.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { after, before, test } from 'node:test';

import { chromium } from 'playwright-core';

const web = path.dirname(path.dirname(fileURLToPath(import.meta.url)));
const dir = path.join(process.env.MESHSEQ_WEB_TEST_DIR, 'gltf');
const bin = process.env.MESHSEQ_BINARY;
const dataDir = process.env.MESHSEQ_DATA_DIR ?? '';
const executablePath = process.env.MESHSEQ_CHROMIUM ?? '/usr/bin/chromium';
const chicken = path.join(dataDir, 'chicken');
const haveChicken = fs.existsSync(path.join(chicken, 'chicken.pc2'));
// Agreement asked of three.js and meshseq, relative to the frame's largest
// coordinate: both add float32 targets at the same weights, three.js in
// double and meshseq in float, so they differ by a few float ulps per target.
const kRelativeTolerance = 2e-5;

// Same flags as browser.test.mjs (closed network, root, no GPU).
const chromiumArgs = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

let server = null, base = '', context = null, profile = '';

function meshseq(...args) {
  return execFileSync(bin, args, { encoding: 'utf8' });
}

// name -> { glb, pc2, fps, frames }: each file encoded and evaluated by meshseq.
const files = {};
function prepare(name, input, extra) {
  const glb = path.join(dir, `${name}.glb`);
  const pc2 = path.join(dir, `${name}.pc2`);
  console.log(meshseq('encode', ...input, '-o', glb, '-y', ...extra).trim());
  meshseq('convert', '-i', glb, '-o', pc2, '-y');
  const info = JSON.parse(meshseq('info', '-i', glb, '--json'));
  files[name] = { glb, pc2, fps: info.frame_rate, frames: info.frames };
}

function readPc2(file) {
  const b = fs.readFileSync(file);
  assert.equal(b.subarray(0, 11).toString('latin1'), 'POINTCACHE2');
  const points = b.readInt32LE(16), samples = b.readInt32LE(28);
  const floats = new Float32Array(b.buffer.slice(b.byteOffset + 32, b.byteOffset + 32 + 12 * points * samples));
  return { points, samples, floats };
}

function serve() {
  const roots = { '/web/': web, '/files/': dir };
  const types = { '.html': 'text/html', '.mjs': 'text/javascript', '.js': 'text/javascript', '.glb': 'model/gltf-binary',
    '.wasm': 'application/wasm' };
  return http.createServer((req, res) => {
    const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    const prefix = Object.keys(roots).find((p) => url.startsWith(p));
    const file = prefix && path.resolve(roots[prefix], url.slice(prefix.length));
    if (!file || !file.startsWith(roots[prefix]) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] ?? 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
}

before(async () => {
  fs.mkdirSync(dir, { recursive: true });
  meshseq('demo', '-o', path.join(dir, 'demo'));
  const sample = ['-i', path.join(dir, 'demo', 'sample.glb')];
  prepare('sample-meshopt', sample, ['--kg', '0.5']);
  prepare('sample-quantize', sample, ['--kg', '0.5', '--gltf-compression', 'quantize']);
  prepare('sample-none', sample, ['--kg', '0.5', '--gltf-compression', 'none']);
  prepare('sample-ranges', sample, ['--kg', '0.5', '--gltf-range-frames', '25', '--normals']);
  if (haveChicken) {
    const c = ['-i', path.join(chicken, 'chicken.pc2'), '--mesh', path.join(chicken, 'chicken.obj')];
    prepare('chicken', c, ['--kg', '0.2']);
    prepare('chicken-ranges', c, ['--kg', '0.2', '--gltf-range-frames', '100']);
  } else {
    console.log(`chicken not found (${chicken}): its files are not checked`);
  }
  server = serve();
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  base = `http://127.0.0.1:${server.address().port}`;
  profile = fs.mkdtempSync(path.join(os.tmpdir(), 'meshseq-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath, headless: true, args: chromiumArgs, viewport: { width: 960, height: 600 },
  });
});

after(async () => {
  await context?.close();
  server?.close();
  if (profile) fs.rmSync(profile, { recursive: true, force: true });
});

async function openPage() {
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  await page.goto(`${base}/web/test/gltf_playback.html`);
  await page.waitForFunction(() => window.meshseqGltfReady === true);
  return { page, problems };
}

// Every frame three.js plays against meshseq's evaluation of the same file.
async function checkPlayback(name) {
  const f = files[name];
  const { page, problems } = await openPage();
  const loaded = await page.evaluate((url) => window.meshseqGltf.load(url), `${base}/files/${path.basename(f.glb)}`);
  const expected = readPc2(f.pc2);
  assert.equal(loaded.vertices, expected.points);
  assert.equal(expected.samples, f.frames);
  assert.ok(loaded.targets.every((k) => k > 0), `every mesh has morph targets: ${loaded.targets}`);
  // Frame k is at float32(k / fps), the key times the writer stores.
  const times = Array.from({ length: f.frames }, (_, k) => Math.fround(k / f.fps));
  let worst = 0;
  for (let first = 0; first < f.frames; first += 50) {
    const chunk = await page.evaluate((t) => window.meshseqGltf.positions(t), times.slice(first, first + 50));
    chunk.forEach((b64, i) => {
      const k = first + i;
      const buf = Buffer.from(b64, 'base64');
      const got = new Float32Array(buf.buffer, buf.byteOffset, buf.length / 4);
      const want = expected.floats.subarray(3 * expected.points * k, 3 * expected.points * (k + 1));
      let scale = 0, diff = 0;
      for (let j = 0; j < want.length; ++j) {
        scale = Math.max(scale, Math.abs(want[j]));
        diff = Math.max(diff, Math.abs(got[j] - want[j]));
      }
      worst = Math.max(worst, diff / scale);
      assert.ok(diff <= kRelativeTolerance * scale, `${name} frame ${k}: three.js and meshseq differ by ${diff} (scale ${scale})`);
    });
  }
  console.log(`${name}: ${loaded.meshes} mesh node(s), ${loaded.targets.join('+')} morph targets, ${f.frames} frames: ` +
    `three.js equals meshseq within ${worst.toExponential(2)} of the largest coordinate`);
  assert.deepEqual(problems, []);
  return page;
}

for (const name of ['sample-meshopt', 'sample-quantize', 'sample-none', 'sample-ranges']) {
  test(`three.js plays ${name}.glb as meshseq evaluates it`, { timeout: 120000 }, async () => {
    const page = await checkPlayback(name);
    await page.close();
  });
}

test('three.js plays chicken at KG 0.2 % (one range and four); the README picture', { timeout: 240000 }, async (t) => {
  if (!haveChicken) {
    t.skip(`chicken not found (${chicken})`);
    return;
  }
  await (await checkPlayback('chicken-ranges')).close();
  const page = await checkPlayback('chicken');
  await page.evaluate((time) => window.meshseqGltf.render(time), Math.fround(215 / files.chicken.fps));
  const shot = path.join(process.env.MESHSEQ_WEB_TEST_DIR, 'gltf-chicken.png');
  await page.locator('#canvas').screenshot({ path: shot });
  assert.ok(fs.statSync(shot).size > 10000);
  console.log(`screenshot: ${shot}`);
  await page.close();
});
