// MSQLoader: loads a meshseq .msq (a compressed animated triangle mesh) into
// three.js, written as three.js loaders are (DRACOLoader's worker pool and
// decoder path):
//
//   import { MSQLoader } from 'meshseq-three';
//   const loader = new MSQLoader().setDecoderPath('/meshseq/');  // msq.js + dist/
//   const player = await loader.loadAsync('chicken.msq');
//   scene.add(player.mesh);
//   player.play();
//   const timer = new THREE.Timer();
//   renderer.setAnimationLoop((t) => { player.update(timer.update(t).getDelta()); renderer.render(scene, camera); });
//
// The result is an MSQPlayer (MSQPlayer.js): the mesh and its playback. It
// resolves once the first GOF is decoded; the rest streams GOF by GOF through
// the loader's workers (at most workerLimit, each running the WASM decoder
// through msq.js's MsqFile API), for as long as the player lives.
import { FileLoader, Loader } from 'three';

import { MSQPlayer } from './MSQPlayer.js';

export { MSQPlayer };

// A damaged or unreadable file, the decoder not found, a worker that failed.
// The message is one line: the decoder's, naming the file and the offset,
// frame or GOF ("chicken.msq: offset 61: chunk 'C' of 39 bytes runs past ...").
export class MSQError extends Error {
  constructor(message) {
    super(message);
    this.name = 'MSQError';
  }
}

function baseUrl() {
  return globalThis.document?.baseURI ?? globalThis.location?.href ?? import.meta.url;
}

function fileName(url) {
  try {
    const name = decodeURIComponent(new URL(url, baseUrl()).pathname.split('/').pop());
    if (name) return name;
  } catch {
    // not a URL with a path (data:, blob:): the default name
  }
  return 'input.msq';
}

// A copy the loader owns (the workers get copies of it as they open the file).
function ownBytes(data) {
  if (data instanceof ArrayBuffer) return data.slice(0);
  if (ArrayBuffer.isView(data)) return data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
  throw new MSQError(`MSQLoader: parse() takes an ArrayBuffer or a typed array, not ${Object.prototype.toString.call(data)}`);
}

// Module workers must come from the page's origin: one served elsewhere (a
// CDN) is started through a same-origin blob that imports it (one blob per
// worker script, kept: workers may start at any time).
const shims = new Map();

function startWorker(url) {
  const href = new URL(url).href;
  if (!globalThis.location || new URL(href).origin === globalThis.location.origin) return new Worker(href, { type: 'module' });
  if (!shims.has(href)) {
    shims.set(href, URL.createObjectURL(new Blob([`import ${JSON.stringify(href)};`], { type: 'text/javascript' })));
  }
  return new Worker(shims.get(href), { type: 'module' });
}

// Up to `limit` workers, one task at a time each; tasks queue in order and
// go to an idle worker that has the file open, else to a new worker, else to
// any idle one (which opens the file first from the loader's copy).
class DecoderPool {
  constructor(decoder, limit) {
    this.decoder = decoder;
    this.limit = limit;
    this.workers = [];
    this.queue = [];
    this.files = new Set();
    this.nextId = 1;
    this.released = false;
    this.broken = null;  // the MSQError of a worker that could not start
  }

  addFile(bytes, name) {
    // spare: ArrayBuffers of GOFs the file's player dropped, for the next
    // decodes to write into (no allocation, no page faults per GOF).
    const file = { id: this.nextId++, bytes, name, spare: [] };
    this.files.add(file);
    return file;
  }

  // The decoder interface MSQPlayer reads through.
  source(file) {
    return {
      decode: (g) => this.submit(file, 'decode', { g }),
      // The positions of a decoded GOF the caller no longer reads.
      recycle: (positions) => {
        if (this.files.has(file) && positions?.buffer?.byteLength > 0 && file.spare.length < 2 * this.limit) {
          file.spare.push(positions.buffer);
        }
      },
      close: () => this.closeFile(file),
    };
  }

  submit(file, type, args = {}) {
    const task = { id: this.nextId++, file, type, ...args };
    task.promise = new Promise((resolve, reject) => {
      task.resolve = resolve;
      task.reject = reject;
    });
    task.cancel = () => {
      const i = this.queue.indexOf(task);
      if (i >= 0) {
        this.queue.splice(i, 1);
        task.reject(new MSQError(`${file.name}: ${type === 'decode' ? `GOF ${args.g}` : type} cancelled`));
      }
    };
    if (this.broken) task.reject(this.broken);
    else if (!this.files.has(file)) task.reject(new MSQError(`${file.name}: closed`));
    else {
      this.queue.push(task);
      this.pump();
    }
    return task;
  }

  closeFile(file) {
    if (!this.files.delete(file)) return;
    file.spare = [];
    for (const task of this.queue.filter((t) => t.file === file)) task.cancel();
    for (const w of this.workers) {
      if (w.files.delete(file.id)) w.worker.postMessage({ type: 'close', file: file.id });
    }
    if (this.released && this.files.size === 0) this.terminate();
  }

  // The loader is done with the pool: it ends when its last file closes.
  release() {
    this.released = true;
    if (this.files.size === 0) this.terminate();
  }

  terminate() {
    for (const w of this.workers) w.worker.terminate();
    this.workers = [];
    for (const task of this.queue.splice(0)) task.reject(new MSQError(`${task.file.name}: the loader was disposed`));
  }

  pump() {
    while (this.queue.length > 0) {
      const task = this.queue[0];
      const w = this.idleWorker(task.file);
      if (!w) return;
      this.queue.shift();
      this.start(w, task);
    }
  }

  idleWorker(file) {
    const idle = this.workers.filter((w) => !w.task);
    return idle.find((w) => w.files.has(file.id)) ?? (this.workers.length < this.limit ? this.spawn() : idle[0]) ?? null;
  }

  spawn() {
    const w = { worker: startWorker(new URL('./MSQWorker.js', import.meta.url)), task: null, files: new Set() };
    w.worker.onmessage = ({ data }) => {
      const task = w.task;
      if (!task || data.task !== task.id) return;
      w.task = null;
      if (data.error !== undefined) task.reject(new MSQError(data.error));
      else task.resolve(data.result);
      this.pump();
    };
    w.worker.onerror = (event) => {
      event.preventDefault?.();
      this.broken = new MSQError(`MSQLoader: the decoding worker failed (${event.message ?? 'MSQWorker.js did not load'})`);
      this.workers = this.workers.filter((x) => x !== w);
      w.worker.terminate();
      w.task?.reject(this.broken);
      for (const task of this.queue.splice(0)) task.reject(this.broken);
    };
    w.worker.postMessage({ type: 'init', decoder: this.decoder });
    this.workers.push(w);
    return w;
  }

  start(w, task) {
    w.task = task;
    const { file } = task;
    if (task.type === 'open' || !w.files.has(file.id)) {
      w.files.add(file.id);
      // The bytes are copied (structured clone): the loader keeps its copy for other workers.
      w.worker.postMessage({ type: 'open', task: task.type === 'open' ? task.id : 0, file: file.id, name: file.name, buffer: file.bytes });
    }
    if (task.type === 'decode') {
      const into = file.spare.pop();
      w.worker.postMessage({ type: 'decode', task: task.id, file: file.id, g: task.g, into }, into ? [into] : []);
    }
  }
}

export class MSQLoader extends Loader {
  constructor(manager) {
    super(manager);
    this.workerLimit = 2;
    this.decoderPaths = null;  // { js, wasm }; by default the package's decoder/ folder
    this._pool = null;
  }

  // Where the decoder is: the folder holding msq.js (with dist/msq_wasm.js and
  // dist/msq_wasm.wasm below it), relative to the page; or { js, wasm } naming
  // msq.js and msq_wasm.wasm. Default: the decoder/ folder of this package.
  // Takes effect for the workers started after it.
  setDecoderPath(path) {
    const base = baseUrl();
    if (typeof path === 'object' && path !== null) {
      const js = new URL(path.js, base).href;
      this.decoderPaths = { js, wasm: new URL(path.wasm ?? 'dist/msq_wasm.wasm', path.wasm ? base : js).href };
    } else {
      const dir = new URL(String(path).endsWith('/') ? String(path) : `${path}/`, base);
      this.decoderPaths = { js: new URL('msq.js', dir).href, wasm: new URL('dist/msq_wasm.wasm', dir).href };
    }
    if (this._pool) this._pool.decoder = this.decoderPaths;
    return this;
  }

  // The most workers decoding at once (default 2); each holds a copy of the
  // files it decodes and one GOF's working memory.
  setWorkerLimit(workerLimit) {
    this.workerLimit = Math.max(1, Math.floor(workerLimit));
    if (this._pool) this._pool.limit = this.workerLimit;
    return this;
  }

  // onLoad(player) once the first GOF is decoded; onError(error) with an
  // MSQError (or FileLoader's HttpError) otherwise.
  load(url, onLoad, onProgress, onError) {
    const loader = new FileLoader(this.manager);
    loader.setPath(this.path);
    loader.setResponseType('arraybuffer');
    loader.setRequestHeader(this.requestHeader);
    loader.setWithCredentials(this.withCredentials);
    // Like GLTFLoader: the manager counts the item until it is parsed.
    this.manager.itemStart(url);
    const fail = (err) => {
      if (onError) onError(err);
      else console.error(err);
      this.manager.itemError(url);
      this.manager.itemEnd(url);
    };
    const name = fileName(this.path + url);
    loader.load(
      url,
      (buffer) => {
        this.parseAsync(buffer, name).then((player) => {
          onLoad(player);
          this.manager.itemEnd(url);
        }, fail);
      },
      onProgress,
      fail,
    );
  }

  parse(buffer, onLoad, onError, name) {
    this.parseAsync(buffer, name).then(onLoad, onError ?? ((err) => console.error(err)));
  }

  // An MSQPlayer for the .msq in `buffer` (ArrayBuffer or typed array, copied);
  // `name` is the file name in error messages.
  async parseAsync(buffer, name = 'input.msq') {
    const bytes = ownBytes(buffer);
    if (!this._pool) this._pool = new DecoderPool(this.decoderPaths ?? this._defaultDecoder(), this.workerLimit);
    const pool = this._pool;
    const file = pool.addFile(bytes, name);
    let player = null;
    try {
      const { header, faces } = await pool.submit(file, 'open').promise;
      player = new MSQPlayer(pool.source(file), header, faces, { name });
      // Until the first frame shows, a failure is this load's error (the seek
      // rejects with it): another GOF decoded ahead that fails meanwhile (a
      // lifting file's next GOF needs this one's LF stream) is not logged.
      const quiet = () => {};
      player.addEventListener('error', quiet);
      try {
        await player.seekFrame(0);
      } finally {
        player.removeEventListener('error', quiet);
      }
      return player;
    } catch (err) {
      if (player) player.dispose();
      else pool.closeFile(file);
      throw err;
    }
  }

  // Ends the workers once the players loaded so far are disposed (they
  // stream through them); a later load starts new ones.
  dispose() {
    this._pool?.release();
    this._pool = null;
    return this;
  }

  _defaultDecoder() {
    const dir = new URL('./decoder/', import.meta.url);
    return { js: new URL('msq.js', dir).href, wasm: new URL('dist/msq_wasm.wasm', dir).href };
  }
}
