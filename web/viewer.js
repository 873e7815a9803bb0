// The meshseq viewer: open a .msq (and optionally its original), play it,
// and see what compression did (per-vertex error heat map, side by side, the
// numbers). Decoding runs in msq_worker.js, GOF by GOF: playback starts with
// the first GOF. URL parameters ?msq=URL&ref=URL open files served next to
// the page (what `meshseq view` prints).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { ErrorAccumulator, vertexErrors } from './metrics.js';
import { readReference } from './reference.js';

const $ = (id) => document.getElementById(id);
const DEFAULT_FPS = 25;  // when the file stores no frame rate (PC2 input)

// ---------------------------------------------------------------------------
// State

const state = {
  msqName: '',
  header: null,
  faces: null,
  frames: [],            // decoded frames (Float32Array views), in order
  decodedFrames: 0,      // frames 0 .. decodedFrames-1 are decoded
  decodeMs: 0,
  openMs: 0,
  firstGofMs: 0,
  decodeStart: 0,
  decodeDone: false,
  ref: null,             // { frames, vertices, positions, name }
  refFiles: null,        // original picked before the .msq, checked when the header arrives
  metrics: null,         // ErrorAccumulator, frames fed in order
  metricsResult: null,
  frame: 0,
  playing: false,
  time: 0,               // playback position in frames (fractional)
  worker: null,
  error: '',
};

// ---------------------------------------------------------------------------
// Rendering

const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setClearColor(0x202328);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
const controls = new OrbitControls(camera, canvas);

function makeScene() {
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404048, 1.6));
  const light = new THREE.DirectionalLight(0xffffff, 1.8);
  light.position.set(1, 2, 3);
  camera.add(light.clone());
  scene.add(light);
  return scene;
}
const sceneDecoded = makeScene();
const sceneOriginal = makeScene();
sceneDecoded.add(camera);

const materials = {
  shaded: new THREE.MeshStandardMaterial({ color: 0xc8c8c8, roughness: 0.7, metalness: 0.0, side: THREE.DoubleSide }),
  heat: new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.8, metalness: 0.0, side: THREE.DoubleSide }),
  original: new THREE.MeshStandardMaterial({ color: 0xb8c4d0, roughness: 0.7, metalness: 0.0, side: THREE.DoubleSide }),
};
let meshDecoded = null, meshOriginal = null;

function makeGeometry(vertices, faces) {
  const g = new THREE.BufferGeometry();
  g.setIndex(new THREE.BufferAttribute(faces, 1));
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * vertices), 3).setUsage(THREE.DynamicDrawUsage));
  return g;
}

function buildMeshes() {
  for (const m of [meshDecoded, meshOriginal]) if (m) { m.parent.remove(m); m.geometry.dispose(); }
  const { vertices } = state.header;
  const gd = makeGeometry(vertices, state.faces);
  gd.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * vertices), 3).setUsage(THREE.DynamicDrawUsage));
  meshDecoded = new THREE.Mesh(gd, materials.shaded);
  sceneDecoded.add(meshDecoded);
  meshOriginal = new THREE.Mesh(makeGeometry(vertices, state.faces), materials.original);
  sceneOriginal.add(meshOriginal);
}

function fitCamera(positions) {
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  for (let i = 0; i < positions.length; i += 3) box.expandByPoint(v.set(positions[i], positions[i + 1], positions[i + 2]));
  const sphere = box.getBoundingSphere(new THREE.Sphere());
  const r = sphere.radius || 1;
  // Fit the narrower of the two fields of view, for a half-width (side by
  // side) viewport, so the mesh fits either way.
  const aspect = Math.max(1, canvas.clientWidth / 2) / Math.max(1, canvas.clientHeight);
  const vfov = THREE.MathUtils.degToRad(camera.fov);
  const hfov = 2 * Math.atan(Math.tan(vfov / 2) * aspect);
  const d = r / Math.sin(Math.min(vfov, hfov) / 2);
  camera.near = d / 100;
  camera.far = d * 100;
  camera.position.copy(sphere.center).add(new THREE.Vector3(0.35, 0.25, 1).normalize().multiplyScalar(0.8 * d));
  camera.updateProjectionMatrix();
  controls.target.copy(sphere.center);
  controls.update();
  followCenter = centroid(positions);
}

// Follow: the camera moves with the mesh's centroid (animations that travel,
// like chicken crossing the road, stay in view).
let followCenter = null;

function centroid(positions) {
  let x = 0, y = 0, z = 0;
  const n = positions.length / 3;
  for (let i = 0; i < positions.length; i += 3) { x += positions[i]; y += positions[i + 1]; z += positions[i + 2]; }
  return new THREE.Vector3(x / n, y / n, z / n);
}

function follow(positions) {
  if (!$('follow').checked || !followCenter) return;
  const c = centroid(positions);
  const delta = c.clone().sub(followCenter);
  camera.position.add(delta);
  controls.target.add(delta);
  controls.update();
  followCenter = c;
}

// Turbo colour map (Google's polynomial fit), as a lookup table in linear RGB.
const LUT_SIZE = 256;
const turboLut = new Float32Array(3 * LUT_SIZE);
const turboCss = [];
{
  const c = new THREE.Color();
  for (let k = 0; k < LUT_SIZE; ++k) {
    const t = k / (LUT_SIZE - 1);
    const r = 0.13572138 + t * (4.6153926 + t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
    const g = 0.09140261 + t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
    const b = 0.1066733 + t * (12.64194608 + t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
    c.setRGB(Math.min(1, Math.max(0, r)), Math.min(1, Math.max(0, g)), Math.min(1, Math.max(0, b)), THREE.SRGBColorSpace);
    turboLut.set([c.r, c.g, c.b], 3 * k);
    if (k % 32 === 0 || k === LUT_SIZE - 1) turboCss.push(`#${c.getHexString(THREE.SRGBColorSpace)}`);
  }
  $('legend-bar').style.background = `linear-gradient(to right, ${turboCss.join(', ')})`;
}

let errorScratch = null;

function heatScaleMax() {
  const max = state.metricsResult?.maxVertexError ?? state.metrics?.maxVertexError ?? 0;
  return (max * Number($('heat-scale').value)) / 100;
}

function colourHeat(k) {
  const { vertices } = state.header;
  if (!errorScratch || errorScratch.length !== vertices) errorScratch = new Float32Array(vertices);
  const err = vertexErrors(refFrame(k), state.frames[k], errorScratch);
  const max = heatScaleMax();
  const colors = meshDecoded.geometry.attributes.color;
  const out = colors.array;
  const scale = max > 0 ? (LUT_SIZE - 1) / max : 0;
  for (let i = 0; i < vertices; ++i) {
    const j = 3 * Math.min(LUT_SIZE - 1, Math.round(err[i] * scale));
    out[3 * i] = turboLut[j];
    out[3 * i + 1] = turboLut[j + 1];
    out[3 * i + 2] = turboLut[j + 2];
  }
  colors.needsUpdate = true;
}

function refFrame(k) {
  const n = 3 * state.ref.vertices;
  return state.ref.positions.subarray(k * n, (k + 1) * n);
}

function setPositions(mesh, positions) {
  const attr = mesh.geometry.attributes.position;
  attr.array.set(positions);
  attr.needsUpdate = true;
  mesh.geometry.computeVertexNormals();
  mesh.geometry.computeBoundingSphere();
}

let shownFrame = -1, shownKey = '';

function showFrame(k) {
  if (!meshDecoded || k >= state.decodedFrames) return;
  const heat = $('heat').checked && state.ref !== null;
  const side = $('side').checked && state.ref !== null;
  const key = `${heat}|${side}|${$('heat-scale').value}|${state.metricsResult !== null}`;
  if (k === shownFrame && key === shownKey) return;
  shownFrame = k;
  shownKey = key;
  setPositions(meshDecoded, state.frames[k]);
  follow(state.frames[k]);
  if (heat) colourHeat(k);
  if (side) setPositions(meshOriginal, refFrame(k));
  updateFrameText();
}

function render() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
  }
  const side = $('side').checked && state.ref !== null && meshOriginal !== null;
  const heat = $('heat').checked && state.ref !== null;
  const wire = $('wireframe').checked;
  for (const m of Object.values(materials)) m.wireframe = wire;
  if (meshDecoded) meshDecoded.material = heat ? materials.heat : materials.shaded;
  $('labels').hidden = !side;
  renderer.setScissorTest(side);
  if (side) {
    const half = Math.floor(w / 2);
    camera.aspect = half / h;
    camera.updateProjectionMatrix();
    renderer.setViewport(0, 0, half, h);
    renderer.setScissor(0, 0, half, h);
    renderer.render(sceneOriginal, camera);
    renderer.setViewport(half, 0, w - half, h);
    renderer.setScissor(half, 0, w - half, h);
    renderer.render(sceneDecoded, camera);
  } else {
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    renderer.setViewport(0, 0, w, h);
    renderer.render(sceneDecoded, camera);
  }
}

// ---------------------------------------------------------------------------
// Playback

function fps() {
  return state.header && state.header.frameRate > 0 ? state.header.frameRate : DEFAULT_FPS;
}

let lastTick = performance.now();
let fpsCounter = { frames: 0, since: performance.now(), shown: 0 };

function tick(now) {
  const dt = Math.min(0.25, (now - lastTick) / 1000);
  lastTick = now;
  if (state.playing && state.header) {
    const F = state.header.frames;
    let t = state.time + dt * fps() * Number($('speed').value);
    if (t >= F) {
      if ($('loop').checked) t %= F;
      else { t = F - 1; setPlaying(false); }
    }
    // Not decoded yet: wait at the last decoded frame.
    if (Math.floor(t) >= state.decodedFrames) t = Math.max(0, state.decodedFrames - 1);
    state.time = t;
    setFrame(Math.floor(t));
  }
  showFrame(state.frame);
  render();
  fpsCounter.frames += 1;
  if (now - fpsCounter.since > 1000) {
    $('fps').textContent = `${Math.round((1000 * fpsCounter.frames) / (now - fpsCounter.since))} fps`;
    fpsCounter = { frames: 0, since: now };
  }
  requestAnimationFrame(tick);
}

function setFrame(k) {
  state.frame = k;
  $('frame-slider').value = String(k);
  updateFrameText();
}

function updateFrameText() {
  const F = state.header?.frames ?? 0;
  const buffering = state.header && state.decodedFrames < F ? ` (decoded ${state.decodedFrames})` : '';
  $('frame').textContent = `frame ${state.frame + (F ? 1 : 0)} / ${F}${buffering}`;
  $('frame').dataset.frame = String(state.frame);
}

function setPlaying(on) {
  state.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
  if (on) state.time = state.frame;
}

// ---------------------------------------------------------------------------
// Numbers

function fmtBytes(n) {
  if (n >= 1 << 20) return `${(n / (1 << 20)).toFixed(2)} MiB (${n.toLocaleString('en')} bytes)`;
  if (n >= 1 << 10) return `${(n / (1 << 10)).toFixed(1)} KiB (${n.toLocaleString('en')} bytes)`;
  return `${n} bytes`;
}

function setStats() {
  const rows = [];
  const h = state.header;
  if (h) {
    const raw = 12 * h.vertices * h.frames;
    rows.push(['file', state.msqName]);
    rows.push(['size', fmtBytes(h.bytes), 'size']);
    rows.push(['bpvf', h.bpvf.toFixed(3), 'bpvf']);
    rows.push(['ratio', `${(raw / h.bytes).toFixed(1)} : 1 vs float32`]);
    rows.push(['frames', `${h.frames} (${h.frameRate > 0 ? `${h.frameRate} fps` : `rate not stored, playing at ${DEFAULT_FPS} fps`})`]);
    rows.push(['vertices', h.vertices.toLocaleString('en')]);
    rows.push(['faces', h.faces.toLocaleString('en')]);
    rows.push(['coder', `${h.profile} profile, GOF ${h.gofSize}, ${h.levels} levels, ${h.clusters} cluster${h.clusters > 1 ? 's' : ''}`]);
    const decodedMs = state.decodeDone ? state.decodeMs : null;
    if (decodedMs !== null) {
      const s = decodedMs / 1000;
      rows.push(['decode', `${decodedMs.toFixed(0)} ms in WASM: ${(h.frames / s).toFixed(0)} frames/s, ` +
        `${((h.frames * h.vertices) / s / 1e6).toFixed(2)} M vertices/s`, 'decode']);
      rows.push(['first frames', `on screen ${state.firstGofMs.toFixed(0)} ms after opening (first GOF)`]);
    } else {
      rows.push(['decode', `${state.decodedFrames} / ${h.frames} frames…`, 'decode']);
    }
  }
  if (state.ref) {
    rows.push(['original', state.ref.name]);
    const m = state.metricsResult;
    if (m) {
      rows.push(['KG error', `${m.kgErrorPercent.toPrecision(6)} %`, 'kg']);
      rows.push(['RMSE', m.rmse.toPrecision(6)]);
      rows.push(['max error', `${m.maxAbsError.toPrecision(6)} (coordinate), ${m.maxVertexError.toPrecision(6)} (vertex)`]);
      rows.push(['PSNR', `${m.psnrDb.toPrecision(6)} dB (bbox diagonal ${m.bboxDiagonal.toPrecision(6)})`]);
    } else {
      rows.push(['KG error', `computing (${state.metrics?.frames ?? 0} frames)…`, 'kg']);
    }
  }
  const tbody = $('stats').tBodies[0];
  tbody.replaceChildren(...rows.map(([k, v, id]) => {
    const tr = document.createElement('tr');
    const a = document.createElement('td');
    const b = document.createElement('td');
    a.textContent = k;
    b.textContent = v;
    if (id) b.id = `stat-${id}`;
    tr.append(a, b);
    return tr;
  }));
  const max = heatScaleMax();
  $('legend').hidden = !($('heat').checked && state.ref);
  $('legend-max').textContent = max > 0 ? `${max.toPrecision(3)}${h?.bboxDiagonal ? ` (${((100 * max) / h.bboxDiagonal).toPrecision(2)} % of diagonal)` : ''}` : '';
  $('heat-scale-value').textContent = `${$('heat-scale').value} %`;
}

function setStatus(kind, text) {
  $('status').dataset.state = kind;
  $('status').textContent = text;
  if (kind === 'error') state.error = text;
}

function updateStatus() {
  if (state.error) return;
  if (!state.header) return;
  const F = state.header.frames;
  if (state.decodedFrames < F) setStatus('decoding', `Decoding: ${state.decodedFrames} / ${F} frames`);
  else if (state.ref && !state.metricsResult) setStatus('decoding', 'Comparing with the original…');
  else setStatus('ready', state.ref ? 'Ready: decoded and compared with the original.' : 'Ready (open the original to see the error).');
}

// Feeds the decoded frames that have an original to the accumulator, in order.
function advanceMetrics() {
  if (!state.ref || !state.metrics || state.metricsResult) return;
  while (state.metrics.frames < state.decodedFrames) {
    const k = state.metrics.frames;
    state.metrics.addFrame(refFrame(k), state.frames[k]);
  }
  if (state.metrics.frames === state.header.frames) state.metricsResult = state.metrics.result();
}

// ---------------------------------------------------------------------------
// Opening files

function resetDecoded() {
  state.worker?.terminate();
  Object.assign(state, {
    header: null, faces: null, frames: [], decodedFrames: 0, decodeMs: 0, openMs: 0, firstGofMs: 0, decodeDone: false,
    metrics: null, metricsResult: null, frame: 0, time: 0, error: '',
  });
  setPlaying(false);
  shownFrame = -1;
}

function openMsq(buffer, name) {
  resetDecoded();
  state.msqName = name;
  setStatus('loading', `Opening ${name}…`);
  state.decodeStart = performance.now();
  const worker = new Worker(new URL('./msq_worker.js', import.meta.url), { type: 'module' });
  state.worker = worker;
  worker.onerror = (e) => setStatus('error', `decoder worker: ${e.message ?? 'failed to start'}`);
  worker.onmessage = ({ data }) => {
    if (worker !== state.worker) return;
    switch (data.type) {
      case 'header':
        state.header = data.header;
        state.faces = data.faces;
        buildMeshes();
        $('frame-slider').max = String(data.header.frames - 1);
        if (state.ref && !checkRefMatches()) state.ref = null;
        if (state.ref) state.metrics = new ErrorAccumulator(data.header.vertices);
        break;
      case 'gof': {
        const n = 3 * state.header.vertices;
        for (let t = 0; t < data.frames; ++t) state.frames[data.first + t] = data.positions.subarray(t * n, (t + 1) * n);
        if (data.g === 0) {
          state.firstGofMs = performance.now() - state.decodeStart;
          fitCamera(state.frames[0]);
          $('play').disabled = false;
          $('frame-slider').disabled = false;
        }
        state.decodedFrames = data.first + data.frames;
        advanceMetrics();
        break;
      }
      case 'done':
        state.decodeMs = data.decodeMs;
        state.openMs = data.openMs;
        state.decodeDone = true;
        advanceMetrics();
        break;
      case 'error':
        setStatus('error', data.message);
        return;
    }
    updateControls();
    setStats();
    updateStatus();
    updateFrameText();
  };
  worker.postMessage({ type: 'open', buffer, name }, [buffer]);
}

function checkRefMatches() {
  const h = state.header, r = state.ref;
  if (h && r && (h.frames !== r.frames || h.vertices !== r.vertices)) {
    setStatus('error', `${r.name} has ${r.frames} frames of ${r.vertices} vertices but ${state.msqName} has ${h.frames} of ${h.vertices}`);
    return false;
  }
  return true;
}

async function openReference(files) {
  setStatus('loading', `Reading ${files.length > 1 ? `${files.length} OBJ files` : files[0].name}…`);
  state.error = '';
  try {
    const ref = await readReference(files, { GLTFLoader });
    ref.name = files.length > 1 ? `${files[0].name} … (${files.length} OBJ files)` : files[0].name;
    state.ref = ref;
    state.metricsResult = null;
    if (state.header) {
      if (!checkRefMatches()) { state.ref = null; return; }
      state.metrics = new ErrorAccumulator(state.header.vertices);
      advanceMetrics();
    }
    $('heat').checked = true;
    $('side').checked = true;
    shownFrame = -1;
  } catch (err) {
    state.ref = null;
    setStatus('error', err.message ?? String(err));
    return;
  }
  updateControls();
  setStats();
  updateStatus();
}

function updateControls() {
  const hasRef = state.ref !== null;
  $('heat').disabled = !hasRef;
  $('side').disabled = !hasRef;
  $('heat-scale').disabled = !hasRef;
}

async function readFiles(fileList) {
  return Promise.all([...fileList].map(async (f) => ({ name: f.name, buffer: await f.arrayBuffer() })));
}

async function openPicked(fileList) {
  const files = await readFiles(fileList);
  const msq = files.filter((f) => f.name.toLowerCase().endsWith('.msq'));
  const others = files.filter((f) => !f.name.toLowerCase().endsWith('.msq'));
  if (msq.length > 0) openMsq(msq[0].buffer, msq[0].name);
  if (others.length > 0) await openReference(others);
}

async function fetchFile(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  const name = decodeURIComponent(new URL(url, location.href).pathname.split('/').pop());
  return { name, buffer: await response.arrayBuffer() };
}

async function openFromQuery() {
  const params = new URLSearchParams(location.search);
  try {
    if (params.get('msq')) {
      const f = await fetchFile(params.get('msq'));
      openMsq(f.buffer, f.name);
    }
    if (params.get('ref')) await openReference([await fetchFile(params.get('ref'))]);
  } catch (err) {
    setStatus('error', err.message ?? String(err));
  }
}

// ---------------------------------------------------------------------------
// Wiring

$('file-msq').addEventListener('change', (e) => openPicked(e.target.files));
$('file-ref').addEventListener('change', (e) => openPicked(e.target.files));
$('play').addEventListener('click', () => setPlaying(!state.playing));
$('frame-slider').addEventListener('input', (e) => {
  const k = Math.min(Number(e.target.value), Math.max(0, state.decodedFrames - 1));
  state.time = k;
  setFrame(k);
});
$('follow').addEventListener('input', () => { if (state.frames[state.frame]) followCenter = centroid(state.frames[state.frame]); });
for (const id of ['heat', 'side', 'wireframe', 'heat-scale']) $(id).addEventListener('input', () => { shownFrame = -1; setStats(); });
document.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement && e.target.type !== 'checkbox' && e.target.type !== 'range') return;
  if (e.key === ' ') { e.preventDefault(); if (state.header) setPlaying(!state.playing); }
  if (e.key === 'ArrowRight' && state.header) setFrame(Math.min(state.frame + 1, state.decodedFrames - 1));
  if (e.key === 'ArrowLeft' && state.header) setFrame(Math.max(state.frame - 1, 0));
});
window.addEventListener('dragover', (e) => { e.preventDefault(); $('drop-hint').hidden = false; });
window.addEventListener('dragleave', (e) => { if (e.relatedTarget === null) $('drop-hint').hidden = true; });
window.addEventListener('drop', (e) => {
  e.preventDefault();
  $('drop-hint').hidden = true;
  if (e.dataTransfer?.files.length) openPicked(e.dataTransfer.files);
});

// For tests and the console: the viewer's state, read-only.
window.meshseqViewer = {
  get frame() { return state.frame; },
  get frames() { return state.header?.frames ?? 0; },
  get decodedFrames() { return state.decodedFrames; },
  get playing() { return state.playing; },
  get header() { return state.header; },
  get metrics() { return state.metricsResult; },
  get decodeMs() { return state.decodeDone ? state.decodeMs : null; },
  get error() { return state.error; },
  play() { setPlaying(true); },
  pause() { setPlaying(false); },
};

setStats();
requestAnimationFrame(tick);
openFromQuery();
