// The viewer in headless Chromium (Debian's chromium driven by playwright-core):
// `meshseq view` serves chicken with its original; the page decodes it in the
// worker, plays (the frame counter advances), shows the KG error `meshseq eval`
// printed, and renders the heat map side by side (screenshot in
// $MESHSEQ_WEB_TEST_DIR/chicken-heatmap.png). Then the generated sample is
// opened through the file pickers with its .glb original (GLTFLoader), and a
// damaged file must give an error line. run.sh skips this where chromium or
// node_modules are missing. The decode throughput in Chromium is printed.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import readline from 'node:readline';
import { after, before, test } from 'node:test';

import { chromium } from 'playwright-core';

const dir = process.env.MESHSEQ_WEB_TEST_DIR;
const bin = process.env.MESHSEQ_BINARY;
const dataDir = process.env.MESHSEQ_DATA_DIR ?? '';
const executablePath = process.env.MESHSEQ_CHROMIUM ?? '/usr/bin/chromium';
const chickenPc2 = path.join(dataDir, 'chicken', 'chicken.pc2');
const haveChicken = fs.existsSync(path.join(dir, 'chicken.msq')) && fs.existsSync(chickenPc2);

// Chromium flags for this machine (closed network, root, no GPU): software
// WebGL through SwiftShader.
const chromiumArgs = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

let server = null, url = '', context = null, profile = '';

async function startView(args) {
  const child = spawn(bin, ['view', ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const lines = readline.createInterface({ input: child.stdout });
  const first = await new Promise((resolve, reject) => {
    lines.once('line', resolve);
    child.once('exit', (code) => reject(new Error(`meshseq view exited with ${code}: ${stderr}`)));
  });
  const m = first.match(/viewer at (http:\/\/127\.0\.0\.1:\d+\/\S*)/);
  assert.ok(m, `meshseq view printed: ${first}`);
  return { child, url: m[1] };
}

before(async () => {
  const args = haveChicken
    ? ['-i', path.join(dir, 'chicken.msq'), '--ref', chickenPc2]
    : ['-i', path.join(dir, 'sample.msq'), '--ref', path.join(dir, 'sample.glb')];
  ({ child: server, url } = await startView(args));
  profile = fs.mkdtempSync(path.join(os.tmpdir(), 'meshseq-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath, headless: true, args: chromiumArgs, viewport: { width: 1280, height: 800 },
  });
});

after(async () => {
  await context?.close();
  server?.kill('SIGINT');
  if (profile) fs.rmSync(profile, { recursive: true, force: true });
});

async function newPage() {
  const page = await context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  return { page, problems };
}

async function waitReady(page, timeout = 120000) {
  await page.waitForFunction(() => {
    const s = document.getElementById('status').dataset.state;
    return s === 'ready' || s === 'error';
  }, null, { timeout });
  const status = await page.locator('#status').textContent();
  assert.equal(await page.locator('#status').getAttribute('data-state'), 'ready', status);
}

// Pixels of the canvas that differ from the background: the mesh was drawn.
async function drawnPixels(page) {
  return page.evaluate(() => {
    const c = document.getElementById('canvas');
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

function readEval(name) {
  return JSON.parse(fs.readFileSync(path.join(dir, `${name}.eval.json`), 'utf8'));
}

test('meshseq view: plays, shows the KG error of meshseq eval, heat map side by side', { timeout: 240000 }, async () => {
  const name = haveChicken ? 'chicken' : 'sample';
  if (!haveChicken) console.log(`chicken not available (${chickenPc2}): using the generated sample`);
  const { page, problems } = await newPage();
  await page.goto(url);
  await waitReady(page);
  const expected = readEval(name);
  const kgText = await page.locator('#stat-kg').textContent();
  assert.equal(kgText, `${expected.kg_error_percent.toPrecision(6)} %`);
  const kg = await page.evaluate(() => window.meshseqViewer.metrics.kgErrorPercent);
  assert.ok(Math.abs(kg - expected.kg_error_percent) <= 1e-12 * expected.kg_error_percent, `${kg} vs ${expected.kg_error_percent}`);

  const frames = await page.evaluate(() => window.meshseqViewer.frames);
  const decodeMs = await page.evaluate(() => window.meshseqViewer.decodeMs);
  const vertices = await page.evaluate(() => window.meshseqViewer.header.vertices);
  console.log(`Chromium WASM decode of ${name}: ${frames} frames in ${decodeMs.toFixed(1)} ms = ` +
    `${(frames / (decodeMs / 1000)).toFixed(0)} frames/s, ${((frames * vertices) / (decodeMs / 1000) / 1e6).toFixed(2)} M vertices/s`);

  // Play: the frame counter advances.
  const start = Number(await page.locator('#frame').getAttribute('data-frame'));
  await page.click('#play');
  await page.waitForFunction((s) => Number(document.getElementById('frame').dataset.frame) >= s + 5, start, { timeout: 20000 });
  assert.equal(await page.evaluate(() => window.meshseqViewer.playing), true);
  await page.click('#play');  // pause
  assert.equal(await page.evaluate(() => window.meshseqViewer.playing), false);

  // Scrub to a frame with motion, heat map and side by side on (the default with an original).
  const target = Math.min(frames - 1, 215);
  await page.evaluate((k) => {
    const s = document.getElementById('frame-slider');
    s.value = String(k);
    s.dispatchEvent(new Event('input'));
  }, target);
  await page.waitForFunction((k) => Number(document.getElementById('frame').dataset.frame) === k, target);
  assert.equal(await page.isChecked('#heat'), true);
  assert.equal(await page.isChecked('#side'), true);
  await page.waitForTimeout(300);
  assert.ok(await drawnPixels(page) > 5000, 'the canvas shows the meshes');
  const shot = path.join(dir, `${name}-heatmap.png`);
  await page.screenshot({ path: shot });
  assert.ok(fs.statSync(shot).size > 10000);
  console.log(`screenshot: ${shot}`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('meshseq view\'s pages are cross-origin isolated: msq.js decodes there on threads, bit for bit as on one', { timeout: 120000 }, async () => {
  const { page, problems } = await newPage();
  await page.goto(url);
  await waitReady(page);
  const r = await page.evaluate(async () => {
    const { MsqFile } = await import('/msq.js');
    const msq = new URL(new URLSearchParams(location.search).get('msq'), location.href).href;
    const bytes = await (await fetch(msq)).arrayBuffer();
    const threaded = await MsqFile.open(bytes, { name: 'threads.msq' });
    const single = await MsqFile.open(bytes, { name: 'one.msq', threads: false });
    let floats = 0, differ = 0;
    for (let g = 0; g < threaded.header.gofCount; ++g) {
      const a = new Uint32Array(threaded.decodeGof(g).positions.buffer);
      const b = new Uint32Array(single.decodeGof(g).positions.buffer);
      floats += a.length;
      if (a.length !== b.length) differ += Math.abs(a.length - b.length);
      for (let i = 0; i < Math.min(a.length, b.length); ++i) differ += a[i] !== b[i];
    }
    const out = { isolated: crossOriginIsolated, threads: threaded.threads, one: single.threads, floats, differ };
    threaded.close();
    single.close();
    return out;
  });
  assert.equal(r.isolated, true, 'meshseq view sends Cross-Origin-Opener-Policy and Cross-Origin-Embedder-Policy');
  assert.ok(r.threads >= 2, `the threaded decoder (${r.threads} threads)`);
  assert.equal(r.one, 1);
  assert.ok(r.floats > 0);
  assert.equal(r.differ, 0, `${r.differ} of ${r.floats} floats differ between the threaded and the one-thread decoder`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('file pickers: the sample with its .glb original; a damaged file gives an error', { timeout: 120000 }, async () => {
  const { page, problems } = await newPage();
  await page.goto(new URL('index.html', url).href);
  await page.setInputFiles('#file-msq', path.join(dir, 'sample.msq'));
  await page.setInputFiles('#file-ref', path.join(dir, 'sample.glb'));
  await waitReady(page);
  const expected = readEval('sample');
  assert.equal(await page.locator('#stat-kg').textContent(), `${expected.kg_error_percent.toPrecision(6)} %`);
  await page.check('#wireframe');
  await page.uncheck('#side');
  await page.waitForTimeout(200);
  assert.ok(await drawnPixels(page) > 1000);

  const bytes = fs.readFileSync(path.join(dir, 'sample.msq'));
  await page.setInputFiles('#file-msq', { name: 'cut.msq', mimeType: 'application/octet-stream', buffer: bytes.subarray(0, 200) });
  await page.waitForFunction(() => document.getElementById('status').dataset.state === 'error');
  assert.match(await page.locator('#status').textContent(), /^cut\.msq: /);
  assert.deepEqual(problems, []);
  await page.close();
});
