// The playback side of MSQLoader: a THREE.Mesh whose positions follow a .msq
// animation, and the controls of an AnimationAction (play, pause, stop, time,
// loop, playbackRate, update(delta) from the render loop).
//
// Streaming: only a window of GOFs is held decoded (the playhead's GOF and
// `lookahead` GOFs after it in the playing direction); GOFs are requested from
// the decoder as they enter the window and dropped as they leave it, so memory
// stays at a few GOFs whatever the file's length. A seek decodes the GOF it
// lands in. Playback never passes a frame that is not decoded: it goes as far
// as the decoded GOFs reach and waits there (as a video buffers).
//
// Timing: frame k is at time k / frameRate and lasts one frame period, so
// duration = frameCount / frameRate and a loop takes exactly that long.
// Interpolation (three.js's constants): InterpolateLinear (default) blends
// frame k and k + 1 by the playhead's fraction, as baked-cache players do;
// the last frame is held, never blended into the first (a loop is a cut).
// InterpolateDiscrete shows frame floor(t * frameRate) as decoded, bit for bit.
// At a whole frame both modes show the decoded positions unchanged.
//
// The decoder is any object with decode(g) -> { promise, cancel() } (promise
// of { g, first, frames, positions: Float32Array frames x V x 3 }) and close(),
// and optionally recycle(positions), which gets the arrays of the GOFs dropped
// (decoded GOFs may then come with reused: true); MSQLoader passes its worker
// pool.
import {
  BufferAttribute,
  BufferGeometry,
  DynamicDrawUsage,
  EventDispatcher,
  InterpolateDiscrete,
  InterpolateLinear,
  Mesh,
  MeshStandardMaterial,
} from 'three';

// Playback rate of files that store none (PC2 input): the viewer's default.
const DEFAULT_FRAME_RATE = 25;
// A playhead this close to a whole frame is on it: t = k / frameRate lands on
// frame k although k / r * r may round below k.
const FRAME_SNAP = 1e-6;

function snap(p) {
  const k = Math.round(p);
  return Math.abs(p - k) < FRAME_SNAP ? k : p;
}

export class MSQPlayer extends EventDispatcher {
  constructor(decoder, header, faces, { name = 'input.msq' } = {}) {
    super();
    this.name = name;
    // { frames, vertices, faces, frameRate, gofSize, gofCount, ... } (msq.js).
    this.header = header;
    this.frameCount = header.frames;
    // Frames per second of playback: the file's, else 25. Settable.
    this.frameRate = header.frameRate > 0 ? header.frameRate : DEFAULT_FRAME_RATE;
    this.loop = true;
    // Speed factor; negative plays backwards.
    this.playbackRate = 1;
    this.interpolation = InterpolateLinear;
    // Vertex normals recomputed for every frame shown (false: the geometry has
    // none; use an unlit material or flatShading).
    this.computeNormals = true;
    // GOFs decoded ahead of the playhead's (at least 1).
    this.lookahead = 2;

    const geometry = new BufferGeometry();
    geometry.setIndex(new BufferAttribute(faces, 1));
    const n = 3 * header.vertices;
    geometry.setAttribute('position', new BufferAttribute(new Float32Array(n), 3).setUsage(DynamicDrawUsage));
    this._material = new MeshStandardMaterial();
    this.mesh = new Mesh(geometry, this._material);
    this.mesh.name = name;

    this._decoder = decoder;
    this._pos = 0;  // the playhead, in frames (fractional), in [0, frameCount)
    this._playing = false;
    this._stalled = false;  // playback waits for the next frame's GOF
    this._behind = false;  // the playhead's frame is not on the mesh yet
    this._cache = new Map();  // g -> decoded GOF
    this._pending = new Map();  // g -> decode task
    this._failed = new Map();  // g -> Error
    this._shownFrame = -1;
    this._shownWeight = 0;
    this._shownNormals = false;
    this._waiters = [];  // seeks waiting for their frame: { resolve, reject }
    this._disposed = false;
    this._stats = { decodedGofs: 0, droppedGofs: 0, reusedBuffers: 0, maxCachedGofs: 0, maxPendingGofs: 0, decodeMs: 0, waits: 0 };
  }

  get geometry() {
    return this.mesh.geometry;
  }

  // Seconds.
  get duration() {
    return this.frameCount / this.frameRate;
  }

  get time() {
    return this._pos / this.frameRate;
  }

  set time(t) {
    this.seek(t).catch(() => {});  // a failure is also an 'error' event
  }

  // The frame the mesh shows (the earlier of the two when blending).
  get frame() {
    return Math.max(0, this._shownFrame);
  }

  get playing() {
    return this._playing;
  }

  // True while playback waits for a GOF to be decoded.
  get waiting() {
    return this._stalled || this._behind;
  }

  // Counters of the streaming: GOFs held decoded and in decoding now, and
  // over the player's life (reusedBuffers: GOFs decoded into the array of one
  // dropped).
  get stats() {
    return { ...this._stats, cachedGofs: this._cache.size, pendingGofs: this._pending.size };
  }

  // At the end of a playback that does not loop, starts over.
  play() {
    const last = this.frameCount - 1;
    const [end, start] = this.playbackRate >= 0 ? [last, 0] : [0, last];
    if (!this.loop && this._pos === end && last > 0) this.seekFrame(start).catch(() => {});
    this._playing = true;
    return this;
  }

  pause() {
    this._playing = false;
    return this;
  }

  stop() {
    this._playing = false;
    this.seekFrame(0).catch(() => {});
    return this;
  }

  // Moves the playhead to `t` seconds (clamped to the sequence); resolves
  // when the mesh shows it, rejects if its GOF cannot be decoded.
  seek(t) {
    return this.seekFrame(t * this.frameRate);
  }

  // As seek(), in frames (fractional frames blend when interpolating).
  seekFrame(f) {
    if (this._disposed) return Promise.reject(new Error(`${this.name}: disposed`));
    if (!Number.isFinite(f)) return Promise.reject(new RangeError(`${this.name}: seek to ${f}`));
    this._pos = snap(Math.min(Math.max(f, 0), this.frameCount - 1));
    const shown = new Promise((resolve, reject) => this._waiters.push({ resolve, reject }));
    this._schedule();
    this._present();
    return shown;
  }

  // Advances the playhead by `delta` seconds when playing and shows the
  // frame: call it once per rendered frame (delta: THREE.Timer's getDelta()).
  update(delta) {
    if (this._disposed) return this;
    if (this._playing && Number.isFinite(delta) && delta !== 0) this._advance(delta * this.frameRate * this.playbackRate);
    this._present();
    return this;
  }

  // Decodes GOF g on its own (not kept): { g, first, frames, positions, ms }.
  decodeGof(g) {
    if (this._disposed) return Promise.reject(new Error(`${this.name}: disposed`));
    return this._decoder.decode(g).promise;
  }

  // Frees the geometry, the default material and the decoder's copy of the file.
  dispose() {
    if (this._disposed) return;
    this._disposed = true;
    this._playing = false;
    for (const task of this._pending.values()) task.cancel();
    this._pending.clear();
    this._cache.clear();
    this._decoder.close();
    this.mesh.geometry.dispose();
    this._material.dispose();
    this._settle(new Error(`${this.name}: disposed`));
  }

  _gofOf(k) {
    return Math.floor(k / this.header.gofSize);
  }

  // The GOFs to hold: the playhead's frame and the next (when blending), then
  // `lookahead` GOFs in the playing direction (wrapping when looping).
  _window() {
    const F = this.frameCount, G = this.header.gofCount;
    const k = Math.floor(this._pos);
    const want = [];
    const add = (g) => {
      if (!want.includes(g)) want.push(g);
    };
    add(this._gofOf(k));
    if (this.interpolation !== InterpolateDiscrete && k + 1 < F) add(this._gofOf(k + 1));
    const dir = this.playbackRate < 0 ? -1 : 1;
    let g = this._gofOf(k);
    for (let i = 0; i < Math.max(1, this.lookahead); ++i) {
      g += dir;
      if (g < 0 || g >= G) {
        if (!this.loop) break;
        g = (g + G) % G;
      }
      add(g);
    }
    return want;
  }

  // Drops what left the window, requests what entered it.
  _schedule() {
    const want = this._window();
    for (const [g, gof] of this._cache) {
      if (!want.includes(g)) {
        this._cache.delete(g);
        this._stats.droppedGofs += 1;
        // Its frames were copied into the geometry when shown: its array can
        // take a later GOF (a decoder without recycle() lets it go).
        this._decoder.recycle?.(gof.positions);
      }
    }
    for (const [g, task] of this._pending) {
      if (!want.includes(g)) {
        this._pending.delete(g);
        task.cancel();
      }
    }
    for (const g of want) {
      if (!this._cache.has(g) && !this._pending.has(g) && !this._failed.has(g)) this._request(g);
    }
    this._stats.maxPendingGofs = Math.max(this._stats.maxPendingGofs, this._pending.size);
  }

  _request(g) {
    const task = this._decoder.decode(g);
    this._pending.set(g, task);
    task.promise.then(
      (gof) => {
        if (this._pending.get(g) !== task) return;  // cancelled, or the player disposed
        this._pending.delete(g);
        this._stats.decodedGofs += 1;
        this._stats.decodeMs += gof.ms ?? 0;
        if (gof.reused) this._stats.reusedBuffers += 1;
        this._cache.set(g, gof);
        this._stats.maxCachedGofs = Math.max(this._stats.maxCachedGofs, this._cache.size);
        this._present();
      },
      (err) => {
        if (this._pending.get(g) !== task) return;
        this._pending.delete(g);
        this._fail(g, err instanceof Error ? err : new Error(String(err)));
      },
    );
  }

  // A GOF that cannot be decoded: reported now, even when it was only decoded
  // ahead; playback stops when it reaches it (_advance). Logged when neither
  // an 'error' listener nor a rejected seek (MSQLoader's first) tells anyone.
  _fail(g, error) {
    this._failed.set(g, error);
    const rejected = this._present();
    if (this._listeners?.error?.length) this.dispatchEvent({ type: 'error', error, message: error.message, gof: g });
    else if (rejected === 0) console.error(error.message);
  }

  // The positions of frame k if its GOF is decoded, else null.
  _frameData(k) {
    const gof = this._cache.get(this._gofOf(k));
    if (!gof) return null;
    const n = 3 * this.header.vertices, t = k - gof.first;
    return gof.positions.subarray(t * n, (t + 1) * n);
  }

  // Frame and blend weight at playhead p.
  _sample(p) {
    const k = Math.floor(p);
    const w = this.interpolation === InterpolateDiscrete || k + 1 >= this.frameCount ? 0 : p - k;
    return { k, w };
  }

  _available(p) {
    const { k, w } = this._sample(p);
    return this._frameData(k) !== null && (w === 0 || this._frameData(k + 1) !== null);
  }

  _advance(df) {
    const F = this.frameCount;
    let p = this._pos + df, wrapped = false, finished = false;
    if (p >= F || p < 0) {
      if (this.loop) {
        p -= F * Math.floor(p / F);
        if (p >= F) p = 0;  // -1e-17 wraps to F in floating point
        wrapped = true;
      } else {
        p = p < 0 ? 0 : F - 1;
        finished = true;
      }
    }
    p = snap(p);
    this._stalled = !this._available(p);
    if (this._stalled) {
      // Not decoded yet: as far toward it as the decoded frames reach, never
      // past a frame that is not decoded (a long delta, after a hidden tab or
      // at a high rate, cannot skip GOFs); then wait there.
      this._stats.waits += 1;
      const dir = df < 0 ? -1 : 1;
      const reach = this._reach(Math.floor(Math.abs(df)), dir);
      if (!reach) {
        const next = this._step(Math.floor(this._pos), dir);
        if (next !== null && this._failed.has(this._gofOf(next.frame))) this._playing = false;
        this._schedule();  // the direction or the window may have changed
        return;
      }
      ({ frame: p, wrapped } = reach);
      finished = false;
    }
    this._pos = p;
    this._schedule();
    if (wrapped) this.dispatchEvent({ type: 'loop' });
    if (finished) {
      this._playing = false;
      this.dispatchEvent({ type: 'finished' });
    }
  }

  // The frame after k in direction dir: { frame, wrapped }, null at an end
  // when not looping.
  _step(k, dir) {
    const next = k + dir;
    if (next >= 0 && next < this.frameCount) return { frame: next, wrapped: false };
    return this.loop ? { frame: (next + this.frameCount) % this.frameCount, wrapped: true } : null;
  }

  // The furthest frame at most `steps` frames from the playhead in direction
  // dir with every frame on the way decoded: { frame, wrapped }, or null.
  _reach(steps, dir) {
    let k = Math.floor(this._pos), wrapped = false, best = null;
    for (let i = 0; i < steps; ++i) {
      const next = this._step(k, dir);
      if (!next || this._frameData(next.frame) === null) break;
      k = next.frame;
      wrapped ||= next.wrapped;
      best = { frame: k, wrapped };
    }
    return best;
  }

  // Shows the playhead's frame when its data is decoded; settles the seeks.
  // Returns how many seeks it rejected.
  _present() {
    if (this._disposed) return 0;
    const { k, w } = this._sample(this._pos);
    if (k === this._shownFrame && w === this._shownWeight && this._shownNormals === this.computeNormals) {
      this._behind = false;
      this._settle(null);
      return 0;
    }
    const a = this._frameData(k), b = w > 0 ? this._frameData(k + 1) : a;
    if (!a || !b) {
      this._behind = true;
      const failed = this._failed.get(this._gofOf(k)) ?? this._failed.get(this._gofOf(w > 0 ? k + 1 : k));
      return failed ? this._settle(failed) : 0;
    }
    const geometry = this.mesh.geometry;
    const position = geometry.attributes.position;
    const out = position.array;
    if (w === 0) {
      out.set(a);
    } else {
      for (let i = 0; i < out.length; ++i) out[i] = a[i] + (b[i] - a[i]) * w;
    }
    position.needsUpdate = true;
    if (this.computeNormals) {
      if (!geometry.attributes.normal) {
        geometry.setAttribute('normal', new BufferAttribute(new Float32Array(out.length), 3).setUsage(DynamicDrawUsage));
      }
      geometry.computeVertexNormals();
    } else if (geometry.attributes.normal) {
      geometry.deleteAttribute('normal');
    }
    geometry.computeBoundingSphere();
    geometry.boundingBox = null;  // recomputed by whoever needs it (Box3.setFromObject)
    this._shownFrame = k;
    this._shownWeight = w;
    this._shownNormals = this.computeNormals;
    this._behind = false;
    this._settle(null);
    this.dispatchEvent({ type: 'frame', frame: k, time: this.time });
    return 0;
  }

  _settle(error) {
    const waiters = this._waiters;
    this._waiters = [];
    for (const { resolve, reject } of waiters) {
      if (error) reject(error);
      else resolve();
    }
    return waiters.length;
  }
}
