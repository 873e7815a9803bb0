// WASM decode throughput in Node: node node_decode.mjs FILE.msq [RUNS] [one]
// Opens the file and decodes every GOF, RUNS times (default 5), with the
// threaded decoder (msq.js's default in Node) or, with `one`, the one-thread
// one; prints the fastest run as JSON (seconds, frames/s, M vertices/s) and
// the first run's time (first_seconds), after untimed runs for at least
// $MESHSEQ_BENCH_WARMUP_SECONDS (default 3): timed_decodes.mjs.
import fs from 'node:fs';
import { MsqFile } from '../msq.js';
import { timedDecodes } from './timed_decodes.mjs';

const [file, runsArg, variant] = process.argv.slice(2);
const runs = Number(runsArg ?? 5);
const threads = variant === 'one' ? false : undefined;
const b = fs.readFileSync(file);
const bytes = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
const warmupMs = 1000 * Number(process.env.MESHSEQ_BENCH_WARMUP_SECONDS ?? 3);
const { best, first } = await timedDecodes(MsqFile, bytes, { runs, threads, warmupMs });
console.log(JSON.stringify({
  engine: `node ${process.version}`, file, runs, threads: best.threads, seconds: best.seconds, first_seconds: first.seconds,
  frames_per_second: best.frames / best.seconds, mvertices_per_second: (best.frames * best.vertices) / best.seconds / 1e6,
}));
