// meshseq's decoder in JavaScript: the WASM build of the decoder-only library
// (dist/msq_wasm.{js,wasm}, scripts/build_wasm.sh) behind a small API.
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

let decoderPromise = null;

// Loads and instantiates the WASM decoder once (later calls share it).
// options.wasmUrl overrides the location of msq_wasm.wasm.
export function loadDecoder(options = {}) {
  if (!decoderPromise) {
    decoderPromise = instantiate(options).catch((err) => {
      decoderPromise = null;
      throw err;
    });
  }
  return decoderPromise;
}

async function instantiate({ wasmUrl } = {}) {
  const glueUrl = new URL('./dist/msq_wasm.js', import.meta.url);
  const binaryUrl = wasmUrl ? new URL(wasmUrl, import.meta.url) : new URL('./dist/msq_wasm.wasm', import.meta.url);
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
  const { default: createMsqWasm } = await import(glueUrl.href);
  // The binary is handed over, so the glue never fetches or reads files.
  return createMsqWasm({ wasmBinary, print: console.log, printErr: console.warn });
}

function cString(m, text) {
  const n = m.lengthBytesUTF8(text) + 1;
  const ptr = m._malloc(n);
  m.stringToUTF8(text, ptr, n);
  return ptr;
}

export class MsqFile {
  // Opens a .msq held in an ArrayBuffer or a typed array (copied into the
  // WASM heap). Throws MsqError with the decoder's message for a damaged file.
  static async open(bytes, { name = 'input.msq' } = {}) {
    const m = await loadDecoder();
    return new MsqFile(m, bytes, name);
  }

  constructor(m, bytes, name) {
    const view = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes.buffer ?? bytes, bytes.byteOffset ?? 0, bytes.byteLength);
    if (view.byteLength >= 2 ** 32) throw new MsqError(`${name}: files of 4 GiB or more are not supported in the browser`);
    this.m = m;
    this.name = name;
    this.byteLength = view.byteLength;
    const ptr = m._malloc(Math.max(1, view.byteLength));
    if (!ptr) throw new MsqError(`${name}: out of memory (${view.byteLength} bytes)`);
    m.HEAPU8.set(view, ptr);
    const namePtr = cString(m, name);
    // msq_open owns ptr from here on, also when it fails.
    this.handle = m._msq_open(ptr, view.byteLength, namePtr);
    m._free(namePtr);
    if (!this.handle) throw new MsqError(m.UTF8ToString(m._msq_last_error()));
    const h = this.handle;
    const frames = m._msq_frame_count(h) >>> 0;
    const vertices = m._msq_vertex_count(h) >>> 0;
    const gofSize = m._msq_gof_size(h) >>> 0;
    this.header = Object.freeze({
      bytes: view.byteLength,
      frames,
      vertices,
      faces: m._msq_face_count(h) >>> 0,
      frameRate: m._msq_frame_rate(h),
      startTime: m._msq_start_time(h),
      gofSize,
      gofCount: m._msq_gof_count(h) >>> 0,
      levels: m._msq_levels(h) >>> 0,
      clusters: m._msq_clusters(h) >>> 0,
      profile: m._msq_profile(h) === 1 ? 'paper' : 'default',
      compensation: m._msq_compensation(h) === 1,
      bboxDiagonal: m._msq_bbox_diagonal(h),
      bpvf: (8 * view.byteLength) / (vertices * frames),
    });
  }

  #check() {
    if (!this.handle) throw new MsqError(`${this.name}: closed`);
  }

  // The triangles: 3 x faces vertex indices (a copy).
  faces() {
    this.#check();
    const n = 3 * this.header.faces;
    const ptr = this.m._msq_faces(this.handle) >>> 0;
    if (n === 0 || ptr === 0) return new Uint32Array(0);
    return this.m.HEAPU32.slice(ptr >>> 2, (ptr >>> 2) + n);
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
  decodeGof(g) {
    this.#check();
    if (!Number.isInteger(g) || g < 0 || g >= this.header.gofCount) {
      throw new MsqError(`${this.name}: GOF ${g} of ${this.header.gofCount}`);
    }
    const ptr = this.m._msq_decode_gof(this.handle, g) >>> 0;
    if (!ptr) throw new MsqError(this.m.UTF8ToString(this.m._msq_last_error()));
    const frames = this.m._msq_gof_frames(this.handle) >>> 0;
    const n = frames * 3 * this.header.vertices;
    const positions = this.m.HEAPF32.slice(ptr >>> 2, (ptr >>> 2) + n);
    return { g, first: this.gofRange(g).first, frames, positions };
  }

  // Frees the WASM memory of this file.
  close() {
    if (this.handle) this.m._msq_close(this.handle);
    this.handle = 0;
  }
}
