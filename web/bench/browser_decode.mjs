// WASM decode throughput in headless Chromium: node browser_decode.mjs FILE.msq [RUNS] [one]
// Serves FILE with `meshseq view` ($MESHSEQ_BINARY, default build/tools/meshseq),
// loads msq.js in a dedicated worker of a blank page of the viewer's origin
// (cross-origin isolated, as the viewer's workers are) and decodes the file
// RUNS times (default 5); with `one` the one-thread decoder. Prints the
// fastest run as JSON, and the first run's time; untimed runs for at least
// $MESHSEQ_BENCH_WARMUP_SECONDS (default 3) come first (timed_decodes.mjs, the
// loop node_decode.mjs times too).
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import readline from 'node:readline';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { timedDecodes } from './timed_decodes.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const [file, runsArg, variant] = process.argv.slice(2);
const runs = Number(runsArg ?? 5);
const oneThread = variant === 'one';
const bin = process.env.MESHSEQ_BINARY ?? path.join(here, '../../build/tools/meshseq');
const server = spawn(bin, ['view', '-i', file], { stdio: ['ignore', 'pipe', 'inherit'] });
const line = await new Promise((resolve) => readline.createInterface({ input: server.stdout }).once('line', resolve));
const url = line.match(/(http:\/\/\S+)/)[1];
const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'meshseq-bench-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.MESHSEQ_CHROMIUM ?? '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync'],
});
try {
  const page = await context.newPage();
  await page.goto(new URL('style.css', url).href);  // same origin, no viewer running
  const msqUrl = new URL(new URL(url).searchParams.get('msq'), url).href;
  // The loop runs in a dedicated worker, where the player's decoding runs
  // (three/MSQWorker.js): there the decoder's threads wait by Atomics.wait. On
  // the page's own thread, where waiting is not allowed, emscripten spins
  // instead, and the spinning thread competes with the workers for the cores.
  const result = await page.evaluate(async ({ msqUrl, runs, oneThread, warmupMs, timedSource }) => {
    const loop = async ({ origin, msqUrl, runs, oneThread, warmupMs }) => {
      const { MsqFile } = await import(new URL('/msq.js', origin).href);
      const bytes = await (await fetch(msqUrl)).arrayBuffer();
      // timedDecodes: defined in the worker's source below.
      const { best, first } = await timedDecodes(MsqFile, bytes, { runs, threads: oneThread ? false : undefined, warmupMs });
      return { ...best, first: first.seconds, isolated: crossOriginIsolated };
    };
    const source = `const timedDecodes = ${timedSource};\nconst loop = ${loop.toString()};\n` +
      'self.onmessage = async ({ data }) => { try { self.postMessage(await loop(data)); } ' +
      'catch (e) { self.postMessage({ error: String(e?.stack ?? e) }); } };';
    const worker = new Worker(URL.createObjectURL(new Blob([source], { type: 'text/javascript' })), { type: 'module' });
    const r = await new Promise((resolve) => {
      worker.onmessage = ({ data }) => resolve(data);
      worker.onerror = (e) => resolve({ error: e.message });
      worker.postMessage({ origin: location.origin, msqUrl, runs, oneThread, warmupMs });
    });
    worker.terminate();
    if (r.error) throw new Error(r.error);
    return { ...r, engine: navigator.userAgent.match(/Chrome\/[\d.]+/)?.[0] ?? 'chromium' };
  }, {
    msqUrl, runs, oneThread, warmupMs: 1000 * Number(process.env.MESHSEQ_BENCH_WARMUP_SECONDS ?? 3),
    timedSource: timedDecodes.toString(),
  });
  console.log(JSON.stringify({
    engine: result.engine, file, runs, threads: result.threads, isolated: result.isolated, seconds: result.seconds, first_seconds: result.first, frames_per_second: result.frames / result.seconds,
    mvertices_per_second: (result.frames * result.vertices) / result.seconds / 1e6,
  }));
} finally {
  await context.close();
  server.kill('SIGINT');
  fs.rmSync(profile, { recursive: true, force: true });
}
