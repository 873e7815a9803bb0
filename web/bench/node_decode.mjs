// WASM decode throughput in Node: node node_decode.mjs FILE.msq [RUNS] [one]
// Opens the file and decodes every GOF, RUNS times (default 5), with the
// threaded decoder (msq.js's default in Node) or, with `one`, the one-thread
// one; prints the fastest run as JSON (seconds, frames/s, M vertices/s) and
// the first run's time (first_seconds). Untimed runs for at least
// $MESHSEQ_BENCH_WARMUP_SECONDS (default 3) come first: V8 compiles WASM to
// baseline code and optimizes a function once it is hot, in the background,
// so the first runs are slower (chicken in Chromium took 59 ms at first, 17
// after about ten runs), as a player is in its first seconds.
import fs from 'node:fs';
import { MsqFile } from '../msq.js';

const [file, runsArg, variant] = process.argv.slice(2);
const runs = Number(runsArg ?? 5);
const threads = variant === 'one' ? false : undefined;
const b = fs.readFileSync(file);
const bytes = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);

// The positions go into one array, reused from GOF to GOF and run to run, as
// a player recycles the buffers of the GOFs it dropped (a fresh array per GOF
// costs its page faults: chicken 31 -> 47 ms here).
let into = null;

async function once() {
  const start = performance.now();
  const f = await MsqFile.open(bytes, { threads });
  for (let g = 0; g < f.header.gofCount; ++g) {
    const { positions } = f.decodeGof(g, { into });
    if (positions.buffer !== into?.buffer) into = positions;  // grown: keep the larger array
  }
  const seconds = (performance.now() - start) / 1000;
  const { frames, vertices } = f.header;
  f.close();
  return { seconds, frames, vertices, threads: f.threads };
}

const warmup = 1000 * Number(process.env.MESHSEQ_BENCH_WARMUP_SECONDS ?? 3);
const warmStart = performance.now();
const first = await once();
while (performance.now() - warmStart < warmup) await once();
let best = null;
for (let i = 0; i < runs; ++i) {
  const r = await once();
  if (!best || r.seconds < best.seconds) best = r;
}
console.log(JSON.stringify({
  engine: `node ${process.version}`, file, runs, threads: best.threads, seconds: best.seconds, first_seconds: first.seconds,
  frames_per_second: best.frames / best.seconds, mvertices_per_second: (best.frames * best.vertices) / best.seconds / 1e6,
}));
