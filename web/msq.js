// meshseq's decoder in JavaScript: the WASM build of the decoder-only library and
// its C API (include/meshseq/meshseq_c.h; dist/msq_wasm.{js,wasm},
// scripts/build_wasm.sh) behind a small API.
//
//   import { MsqFile } from './msq.js';
//   const file = await MsqFile.open(arrayBuffer);         // header, faces, index
//   file.header;                                          // { frames, vertices, ... }
//   for (let g = 0; g < file.header.gofCount; ++g) {
//     const { first, frames, positions } = file.decodeGof(g);  // Float32Array
//   }                                                     // frames x vertices x 3
//   file.close();
//
// Decoding GOF by GOF lets a player start before the whole file is decoded.
// Positions equal the native decoder's bit for bit (web/test/wasm_decoder.test.mjs).
// Works in a browser page, a worker (three/MSQWorker.js) and Node 20 (which reads
// the .wasm from disk, so no fetch is needed: --no-experimental-fetch is fine).

const isNode = typeof process === 'object' && typeof process.versions?.node === 'string';

export class MsqError extends Error {
  constructor(message) {
    super(message);
    this.name = 'MsqError';
  }
}

// The decoder is built in two variants (scripts/build_wasm.sh): one thread
// (dist/msq_wasm.*), and threads (dist/mt/msq_wasm_mt.*), which need shared
// memory: Node, or a page or worker that is cross-origin isolated (meshseq
// view serves its pages so).
const decoderPromises = new Map();  // 'threads' | 'one' -> Promise of the module

function threadsPossible() {
  return typeof SharedArrayBuffer === 'function' && (isNode || globalThis.crossOriginIsolated === true);
}

// Loads and instantiates the WASM decoder once per variant (later calls share
// it). options.wasmUrl overrides the location of msq_wasm.wasm (the threaded
// variant's is looked for in mt/msq_wasm_mt.wasm beside it); options.threads: false
// for the one-thread variant even where threads are possible. When the
// threaded variant cannot start (not built, not served, a pool worker that
// fails), the one-thread variant is used. The module's `threads` is the
// number of threads its decoders use.
export function loadDecoder(options = {}) {
  const key = options.threads !== false && threadsPossible() ? 'threads' : 'one';
  if (!decoderPromises.has(key)) {
    const loaded = key === 'threads'
      ? instantiate(options, true).catch(() => loadDecoder({ ...options, threads: false }))
      : instantiate(options, false);
    decoderPromises.set(key, loaded.catch((err) => {
      decoderPromises.delete(key);
      throw err;
    }));
  }
  return decoderPromises.get(key);
}

async function instantiate({ wasmUrl } = {}, threaded) {
  const path = threaded ? 'mt/msq_wasm_mt' : 'msq_wasm';
  const glueUrl = new URL(`./dist/${path}.${threaded ? 'mjs' : 'js'}`, import.meta.url);
  const binaryUrl = wasmUrl
    ? new URL(threaded ? `${path}.wasm` : wasmUrl, new URL(wasmUrl, import.meta.url))
    : new URL(`./dist/${path}.wasm`, import.meta.url);
  let wasmBinary;
  if (isNode) {
    const fs = await import('node:fs/promises');
    try {
      wasmBinary = await fs.readFile(binaryUrl);
    } catch (err) {
      throw new MsqError(`the WASM decoder is not built (${binaryUrl.pathname}: ${err.code}); run scripts/build_wasm.sh`);
    }
  } else {
    const response = await fetch(binaryUrl);
    if (!response.ok) {
      throw new MsqError(`the WASM decoder is not built (${binaryUrl.href}: HTTP ${response.status}); run scripts/build_wasm.sh`);
    }
    wasmBinary = await response.arrayBuffer();
  }
  // In Node the threaded glue (emscripten 3.1.6) expects CommonJS's require
  // and __dirname while it starts: given for that time only, then taken back.
  const shims = [];
  if (isNode && threaded) {
    const { createRequire } = await import('node:module');
    const { fileURLToPath } = await import('node:url');
    const { dirname } = await import('node:path');
    for (const [key, value] of [['require', createRequire(glueUrl)], ['__dirname', dirname(fileURLToPath(glueUrl))]]) {
      if (!(key in globalThis)) {
        globalThis[key] = value;
        shims.push(key);
      }
    }
  }
  let m;
  try {
    const { default: createMsqWasm } = await import(glueUrl.href);
    // The binary is handed over, so the glue never fetches or reads files
    // (the threaded variant's pool workers get the compiled module from it).
    m = await createMsqWasm({ wasmBinary, print: console.log, printErr: console.warn });
  } finally {
    for (const key of shims) delete globalThis[key];
  }
  // Node: the pool's workers do not keep the process alive.
  if (isNode && threaded) for (const w of m.PThread?.unusedWorkers ?? []) w.unref?.();
  // Its pool, started with it: the decoder's threads, the calling one included.
  m.threads = threaded ? Math.max(1, m.PThread?.unusedWorkers?.length ?? 1) : 1;
  return m;
}

// Views of the WASM heap. The threaded variant's memory can grow on a pool
// thread, which leaves the module's own views on this thread short: views are
// taken afresh from the memory when it has grown.
function heap(m, Type) {
  const buffer = m.wasmMemory ? m.wasmMemory.buffer : m.HEAPU8.buffer;
  if (Type === Uint8Array && m.HEAPU8.buffer === buffer) return m.HEAPU8;
  if (Type === Uint32Array && m.HEAPU32.buffer === buffer) return m.HEAPU32;
  if (Type === Float32Array && m.HEAPF32.buffer === buffer) return m.HEAPF32;
  return new Type(buffer);
}

function cString(m, text) {
  const n = m.lengthBytesUTF8(text) + 1;
  const ptr = m._malloc(n);
  m.stringToUTF8(text, ptr, n);
  return ptr;
}

// The decoder is the C API of include/meshseq/meshseq_c.h (msq_decoder_*).
// Offsets of the structs it fills in the WASM heap, pinned by
// web/wasm/msq_wasm.cpp's static_asserts.
const OPTIONS_BYTES = 32;  // msq_decode_options
const HEADER_BYTES = 64;   // msq_header
const OUT_BYTES = 16;      // three 32-bit out-parameters
const MSQ_PROFILE_PAPER = 1;

// Limits of the browser decoder: WASM memory is at most 4 GB
// (scripts/build_wasm.sh) and this build has no C++ exceptions, so an
// allocation that fails cannot become an error message: the limits keep
// what a hostile header can ask for well inside it (the native defaults
// allow a 4 GB GOF).
const MAX_VERTICES = 2 ** 24;
const MAX_GOF_BYTES = 2 ** 30;

export class MsqFile {
  // Opens a .msq held in an ArrayBuffer or a typed array (copied into the
  // WASM heap). Throws MsqError with the decoder's message for a damaged file.
  // options.threads: false for the one-thread decoder (loadDecoder()).
  static async open(bytes, { name = 'input.msq', threads } = {}) {
    const m = await loadDecoder({ threads });
    return new MsqFile(m, bytes, name);
  }

  constructor(m, bytes, name) {
    const view = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes.buffer ?? bytes, bytes.byteOffset ?? 0, bytes.byteLength);
    if (view.byteLength >= 2 ** 32) throw new MsqError(`${name}: files of 4 GiB or more are not supported in the browser`);
    this.m = m;
    this.name = name;
    this.threads = m.threads;  // the decoder's threads (1: the one-thread variant)
    this.byteLength = view.byteLength;
    // The file's bytes (read by the decoder until close) and a scratch area
    // for the structs and out-parameters of the C API.
    this.bytes = m._malloc(Math.max(1, view.byteLength));
    this.scratch = m._malloc(OPTIONS_BYTES + HEADER_BYTES + OUT_BYTES);
    if (!this.bytes || !this.scratch) {
      this.#free();
      throw new MsqError(`${name}: out of memory (${view.byteLength} bytes)`);
    }
    heap(m, Uint8Array).set(view, this.bytes);
    const options = this.scratch;
    m._msq_decode_options_init(options);
    const u32 = heap(m, Uint32Array);
    u32[options >>> 2] = m.threads;  // the pool's: no thread beyond it can start
    u32[(options + 4) >>> 2] = MAX_VERTICES;
    u32[(options + 16) >>> 2] = MAX_GOF_BYTES;  // max_gof_bytes, a uint64_t: low word
    u32[(options + 20) >>> 2] = 0;
    u32[(options + 24) >>> 2] = 0;  // copy_input: the decoder reads this.bytes
    const namePtr = cString(m, name);
    const status = m._msq_decoder_open(this.bytes, view.byteLength, options, namePtr, this.#out(0));
    m._free(namePtr);
    if (status !== 0) {
      const message = this.#error();
      this.#free();
      throw new MsqError(message);
    }
    this.handle = heap(m, Uint32Array)[this.#out(0) >>> 2];
    const header = this.scratch + OPTIONS_BYTES;
    m._msq_decoder_header(this.handle, header);
    const h = new DataView(heap(m, Uint8Array).buffer, header, HEADER_BYTES);
    const word = (offset) => h.getUint32(offset, true);
    const frames = word(4);
    const vertices = word(8);
    this.header = Object.freeze({
      bytes: view.byteLength,
      frames,
      vertices,
      faces: word(12),
      frameRate: h.getFloat64(40, true),
      startTime: h.getFloat64(48, true),
      gofSize: word(16),
      gofCount: word(20),
      levels: word(24),
      clusters: word(28),
      profile: word(32) === MSQ_PROFILE_PAPER ? 'paper' : 'default',
      compensation: word(36) === 1,
      bboxDiagonal: h.getFloat32(56, true),
      bpvf: (8 * view.byteLength) / (vertices * frames),
    });
  }

  // The address of out-parameter i (a 32-bit word).
  #out(i) {
    return this.scratch + OPTIONS_BYTES + HEADER_BYTES + 4 * i;
  }

  #error() {
    return this.m.UTF8ToString(this.m._msq_last_error());
  }

  #free() {
    if (this.handle) this.m._msq_decoder_close(this.handle);
    if (this.bytes) this.m._free(this.bytes);
    if (this.scratch) this.m._free(this.scratch);
    this.handle = this.bytes = this.scratch = 0;
  }

  #check() {
    if (!this.handle) throw new MsqError(`${this.name}: closed`);
  }

  // The triangles: 3 x faces vertex indices (a copy).
  faces() {
    this.#check();
    if (this.m._msq_decoder_faces(this.handle, this.#out(0), this.#out(1)) !== 0) throw new MsqError(this.#error());
    const u32 = heap(this.m, Uint32Array);
    const ptr = u32[this.#out(0) >>> 2];
    const n = 3 * u32[this.#out(1) >>> 2];
    if (n === 0 || ptr === 0) return new Uint32Array(0);
    return u32.slice(ptr >>> 2, (ptr >>> 2) + n);
  }

  // The frames GOF g covers: [first, first + frames).
  gofRange(g) {
    const { gofSize, frames } = this.header;
    const first = g * gofSize;
    return { first, frames: Math.max(0, Math.min(gofSize, frames - first)) };
  }

  // The GOF holding frame k.
  gofOf(k) {
    return Math.floor(k / this.header.gofSize);
  }

  // Decodes GOF g: { g, first, frames, positions }, positions a Float32Array of
  // frames x vertices x 3 (vertex i of local frame t at 3 (t V + i)).
  // options.into: a Float32Array to reuse; when it holds the GOF, positions is
  // its view of the first frames x vertices x 3 floats, and no memory is
  // allocated (a player recycling the buffers of GOFs it dropped). Otherwise
  // positions is a new array.
  decodeGof(g, { into } = {}) {
    this.#check();
    if (!Number.isInteger(g) || g < 0 || g >= this.header.gofCount) {
      throw new MsqError(`${this.name}: GOF ${g} of ${this.header.gofCount}`);
    }
    if (this.m._msq_decoder_decode_gof(this.handle, g, this.#out(0), this.#out(1), this.#out(2)) !== 0) {
      throw new MsqError(this.#error());
    }
    const u32 = heap(this.m, Uint32Array);
    const ptr = u32[this.#out(0) >>> 2];
    const first = u32[this.#out(1) >>> 2];
    const frames = u32[this.#out(2) >>> 2];
    const n = frames * 3 * this.header.vertices;
    const decoded = heap(this.m, Float32Array).subarray(ptr >>> 2, (ptr >>> 2) + n);
    let positions;
    if (into instanceof Float32Array && into.length >= n) {
      positions = into.subarray(0, n);
      positions.set(decoded);
    } else {
      positions = decoded.slice();
    }
    return { g, first, frames, positions };
  }

  // Frees the WASM memory of this file.
  close() {
    this.#free();
  }
}
