// The meshseq viewer: open a .msq (and optionally its original), play it,
// and see what compression did (per-vertex error heat map, side by side, the
// numbers). The .msq is loaded and played by the three.js loader
// (three/MSQLoader.js: decoding in workers, GOF by GOF, playback from the
// first GOF, a few GOFs held); the numbers come from a second pass over the
// GOFs through the same loader (decodeGof), frames fed to the metrics in
// order and not kept. URL parameters ?msq=URL&ref=URL open files served next
// to the page (what `meshseq view` prints).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MSQLoader } from 'meshseq-three';
import { ErrorAccumulator, vertexErrors } from './metrics.js';
import { readReference } from './reference.js';

const $ = (id) => document.getElementById(id);
// The decoder (msq.js, dist/) is next to the page.
const loader = new MSQLoader().setDecoderPath('./');

// ---------------------------------------------------------------------------
// State

const state = {
  msqName: '',
  header: null,
  player: null,          // MSQPlayer: the decoded mesh and its playback
  opening: 0,            // counts opens: a stale one's player is dropped
  pass: 0,               // counts decoding passes: a stale one stops
  decodedFrames: 0,      // frames 0 .. decodedFrames-1 went through the pass
  decodeMs: 0,
  firstGofMs: 0,
  decodeDone: false,
  ref: null,             // { frames, vertices, positions, name }
  metrics: null,         // ErrorAccumulator, frames fed in order
  metricsResult: null,
  frame: 0,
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

// The decoded mesh is the player's (its positions follow the playback); it
// gets a colour attribute for the heat map.
function buildMeshes(player) {
  if (meshOriginal) { meshOriginal.parent.remove(meshOriginal); meshOriginal.geometry.dispose(); }
  const { vertices } = state.header;
  meshDecoded = player.mesh;
  meshDecoded.material = materials.shaded;
  meshDecoded.geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * vertices), 3).setUsage(THREE.DynamicDrawUsage));
  sceneDecoded.add(meshDecoded);
  meshOriginal = new THREE.Mesh(makeGeometry(vertices, player.geometry.index.array), materials.original);
  sceneOriginal.add(meshOriginal);
}

function decodedPositions() {
  return meshDecoded.geometry.attributes.position.array;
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
  const err = vertexErrors(refFrame(k), decodedPositions(), errorScratch);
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

let decoratedFrame = -1, decoratedKey = '';

// What goes with the frame the player shows: the camera, the heat map, the
// original beside it, the transport.
function decorate() {
  if (!state.player) return;
  const k = state.player.frame;
  const heat = $('heat').checked && state.ref !== null;
  const side = $('side').checked && state.ref !== null;
  const key = `${heat}|${side}|${$('heat-scale').value}|${state.metricsResult !== null}`;
  if (k === decoratedFrame && key === decoratedKey) return;
  if (k !== decoratedFrame) follow(decodedPositions());
  decoratedFrame = k;
  decoratedKey = key;
  if (heat) colourHeat(k);
  if (side) setPositions(meshOriginal, refFrame(k));
  setFrame(k);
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

let lastTick = performance.now();
let fpsCounter = { frames: 0, since: performance.now(), shown: 0 };

function tick(now) {
  const dt = Math.min(0.25, (now - lastTick) / 1000);
  lastTick = now;
  const player = state.player;
  if (player) {
    player.playbackRate = Number($('speed').value);
    player.loop = $('loop').checked;
    player.update(dt);
    decorate();
  }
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
  if (on) state.player?.play();
  else state.player?.pause();
  updatePlayButton();
}

function updatePlayButton() {
  $('play').textContent = state.player?.playing ? 'Pause' : 'Play';
}

// The player decodes the GOF a seek lands in; a failure is its 'error' event.
function seekFrame(k) {
  state.player?.seekFrame(k).catch(() => {});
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
    rows.push(['frames', `${h.frames} (${h.frameRate > 0 ? `${h.frameRate} fps` : `rate not stored, playing at ${state.player?.frameRate} fps`})`]);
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

function refresh() {
  updateControls();
  setStats();
  updateStatus();
  updateFrameText();
}

// Decodes every GOF once, in order, through the loader (its workers), and
// feeds the frames to the metrics when there is an original: the decode time
// and the numbers. Started again when an original arrives.
async function decodePass() {
  const pass = ++state.pass;
  const player = state.player;
  Object.assign(state, { decodedFrames: 0, decodeMs: 0, decodeDone: false, metricsResult: null });
  state.metrics = state.ref ? new ErrorAccumulator(state.header.vertices) : null;
  const n = 3 * state.header.vertices;
  try {
    for (let g = 0; g < state.header.gofCount; ++g) {
      const gof = await player.decodeGof(g);
      if (pass !== state.pass) return;
      state.decodeMs += gof.ms;
      for (let t = 0; t < gof.frames && state.metrics; ++t) {
        state.metrics.addFrame(refFrame(gof.first + t), gof.positions.subarray(t * n, (t + 1) * n));
      }
      state.decodedFrames = gof.first + gof.frames;
      refresh();
    }
    state.decodeDone = true;
    if (state.metrics) state.metricsResult = state.metrics.result();
  } catch (err) {
    if (pass === state.pass) setStatus('error', err.message ?? String(err));
  }
  if (pass === state.pass) refresh();
}

// ---------------------------------------------------------------------------
// Opening files

function resetDecoded() {
  meshDecoded?.removeFromParent();
  state.player?.dispose();
  ++state.pass;
  Object.assign(state, {
    header: null, player: null, decodedFrames: 0, decodeMs: 0, firstGofMs: 0, decodeDone: false,
    metrics: null, metricsResult: null, frame: 0, error: '',
  });
  meshDecoded = null;
  decoratedFrame = -1;
  updatePlayButton();
}

async function openMsq(buffer, name) {
  resetDecoded();
  const opening = ++state.opening;
  state.msqName = name;
  setStatus('loading', `Opening ${name}…`);
  const start = performance.now();
  let player;
  try {
    player = await loader.parseAsync(buffer, name);
  } catch (err) {
    if (opening === state.opening) setStatus('error', err.message ?? String(err));
    return;
  }
  if (opening !== state.opening) {
    player.dispose();
    return;
  }
  state.firstGofMs = performance.now() - start;
  state.player = player;
  state.header = player.header;
  player.interpolation = THREE.InterpolateDiscrete;  // the decoded frames as they are: their error is what is shown
  player.addEventListener('error', (e) => setStatus('error', e.message));
  player.addEventListener('finished', updatePlayButton);
  buildMeshes(player);
  fitCamera(decodedPositions());
  $('frame-slider').max = String(state.header.frames - 1);
  $('play').disabled = false;
  $('frame-slider').disabled = false;
  if (state.ref && !checkRefMatches()) state.ref = null;
  refresh();
  decodePass();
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
      decodePass();
    }
    $('heat').checked = true;
    $('side').checked = true;
    decoratedFrame = -1;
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
$('play').addEventListener('click', () => setPlaying(!state.player?.playing));
$('frame-slider').addEventListener('input', (e) => seekFrame(Number(e.target.value)));
$('follow').addEventListener('input', () => { if (meshDecoded) followCenter = centroid(decodedPositions()); });
for (const id of ['heat', 'side', 'wireframe', 'heat-scale']) $(id).addEventListener('input', () => { decoratedKey = ''; setStats(); });
document.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement && e.target.type !== 'checkbox' && e.target.type !== 'range') return;
  if (!state.player) return;
  if (e.key === ' ') { e.preventDefault(); setPlaying(!state.player.playing); }
  if (e.key === 'ArrowRight') seekFrame(Math.min(state.frame + 1, state.header.frames - 1));
  if (e.key === 'ArrowLeft') seekFrame(Math.max(state.frame - 1, 0));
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
  get playing() { return state.player?.playing ?? false; },
  get player() { return state.player; },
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
