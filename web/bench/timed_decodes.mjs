// The decode loop that node_decode.mjs and browser_decode.mjs time (the
// latter sends it to a page's worker as source text, so it uses nothing
// outside itself): open the file and decode every GOF, into one array reused
// from GOF to GOF and run to run, as a player recycles the buffers of the
// GOFs it dropped (a fresh array per GOF costs its page faults: chicken 31 ->
// 47 ms in Node). Untimed runs for at least warmupMs first: V8 compiles WASM
// to baseline code and optimizes a function once it is hot, in the
// background, so the first runs are slower (chicken in Chromium took 59 ms at
// first, 17 after about ten runs), as a player is in its first seconds.
// Returns the fastest of `runs` and the first run, each { seconds, frames,
// vertices, threads }.
export async function timedDecodes(MsqFile, bytes, { runs, threads, warmupMs }) {
  let into = null;
  const once = async () => {
    const start = performance.now();
    const f = await MsqFile.open(bytes, { threads });
    for (let g = 0; g < f.header.gofCount; ++g) {
      const { positions } = f.decodeGof(g, { into });
      if (positions.buffer !== into?.buffer) into = positions;  // grown: keep the larger array
    }
    const seconds = (performance.now() - start) / 1000;
    const r = { seconds, frames: f.header.frames, vertices: f.header.vertices, threads: f.threads };
    f.close();
    return r;
  };
  const warmStart = performance.now();
  const first = await once();
  while (performance.now() - warmStart < warmupMs) await once();
  let best = null;
  for (let i = 0; i < runs; ++i) {
    const r = await once();
    if (!best || r.seconds < best.seconds) best = r;
  }
  return { best, first };
}
