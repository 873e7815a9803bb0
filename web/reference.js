// Originals the viewer compares a .msq with, read in the browser the way
// meshseq reads them (docs/FORMATS.md), so the error shown is `meshseq eval`'s:
//   .pc2       Point Cache 2 (little endian, 32-byte header)
//   .mdd       LightWave MDD (big endian; Blender's extra first block skipped)
//   .glb/.gltf glTF morph-target animation, through three.js's GLTFLoader
//              (.gltf with embedded buffers only); frame k = base + sum_j w_j
//              delta_j in float32, target order, zero weights skipped
//   .obj x N   an OBJ sequence: several OBJ files picked together, in natural
//              name order (f_2 < f_10); `v` lines only (faces come from the
//              .msq). Numbers are parsed to double then rounded to float32:
//              meshseq rounds once (from_chars), so a rare value may differ
//              in the last bit.
// Every reader returns { frames, vertices, positions } with positions a
// Float32Array of frames x vertices x 3.

export class OriginalError extends Error {}

function fail(name, message) {
  throw new OriginalError(`${name}: ${message}`);
}

export function readPc2(buffer, name = 'original.pc2') {
  if (buffer.byteLength < 32) fail(name, `truncated (${buffer.byteLength} bytes, the header has 32)`);
  const dv = new DataView(buffer);
  const magic = new TextDecoder().decode(new Uint8Array(buffer, 0, 12));
  if (magic !== 'POINTCACHE2\0') fail(name, 'not a PC2 file (bad magic)');
  const version = dv.getInt32(12, true);
  const vertices = dv.getInt32(16, true);
  const frames = dv.getInt32(28, true);
  if (version !== 1) fail(name, `PC2 version ${version} (only 1 is supported)`);
  if (vertices <= 0 || frames <= 0) fail(name, `${frames} frames of ${vertices} vertices`);
  const need = 32 + 12 * vertices * frames;
  if (buffer.byteLength !== need) fail(name, `size ${buffer.byteLength}, the header implies ${need}`);
  // Copy: the floats start at offset 32, aligned for a Float32Array.
  const positions = new Float32Array(buffer.slice(32));
  return { frames, vertices, positions };
}

export function readMdd(buffer, name = 'original.mdd') {
  if (buffer.byteLength < 8) fail(name, 'truncated');
  const dv = new DataView(buffer);
  const frames = dv.getInt32(0, false);
  const vertices = dv.getInt32(4, false);
  if (vertices <= 0 || frames <= 0) fail(name, `${frames} frames of ${vertices} vertices`);
  const block = 12 * vertices;
  const plain = 8 + 4 * frames + block * frames;
  let start;
  if (buffer.byteLength === plain) start = 8 + 4 * frames;
  else if (buffer.byteLength === plain + block) start = 8 + 4 * frames + block;  // Blender's extra rest frame
  else fail(name, `size ${buffer.byteLength}, expected ${plain} or ${plain + block}`);
  const n = 3 * vertices * frames;
  const positions = new Float32Array(n);
  for (let i = 0; i < n; ++i) positions[i] = dv.getFloat32(start + 4 * i, false);
  return { frames, vertices, positions };
}

// glTF through three.js (GLTFLoader is passed in so this module stays
// importable without three, e.g. from Node).
export async function readGltf(buffer, name, GLTFLoader) {
  const loader = new GLTFLoader();
  const gltf = await new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject)).catch((err) =>
    fail(name, `glTF: ${err.message ?? err}`));
  const meshObject = await gltf.parser.getDependency('mesh', 0);
  // A mesh with several primitives is a Group; meshseq reads the first.
  const mesh = meshObject.isMesh ? meshObject : meshObject.children.find((c) => c.isMesh);
  if (!mesh) fail(name, 'no mesh');
  const geometry = mesh.geometry;
  const base = geometry.attributes.position;
  if (!base || base.itemSize !== 3) fail(name, 'the mesh has no POSITION');
  const vertices = base.count;
  const basis = new Float32Array(3 * vertices);
  for (let i = 0; i < vertices; ++i) {
    basis[3 * i] = base.getX(i);
    basis[3 * i + 1] = base.getY(i);
    basis[3 * i + 2] = base.getZ(i);
  }
  const targets = (geometry.morphAttributes.position ?? []).map((a) => {
    const d = new Float32Array(3 * vertices);
    for (let i = 0; i < vertices; ++i) {
      d[3 * i] = a.getX(i);
      d[3 * i + 1] = a.getY(i);
      d[3 * i + 2] = a.getZ(i);
    }
    return d;
  });
  if (!geometry.morphTargetsRelative && targets.length > 0) fail(name, 'morph targets are not relative');
  const t = targets.length;
  // The weights: the first track that drives this mesh's morph targets.
  let keys = null;
  for (const clip of gltf.animations ?? []) {
    const track = clip.tracks.find((tr) => tr.name.endsWith('.morphTargetInfluences'));
    if (track) {
      keys = track;
      break;
    }
  }
  let weightRows;
  if (keys && t > 0) {
    const perKey = keys.values.length / keys.times.length;
    const offset = perKey === 3 * t ? t : 0;  // CUBICSPLINE: in-tangents, values, out-tangents
    if (perKey !== t && perKey !== 3 * t) fail(name, `${perKey} weights per key for ${t} morph targets`);
    weightRows = Array.from(keys.times, (_, k) => keys.values.subarray(k * perKey + offset, k * perKey + offset + t));
  } else {
    weightRows = [Float32Array.from(mesh.morphTargetInfluences ?? new Array(t).fill(0))];
  }
  const frames = weightRows.length;
  const positions = new Float32Array(frames * 3 * vertices);
  const f = Math.fround;
  for (let k = 0; k < frames; ++k) {
    const frame = positions.subarray(3 * vertices * k, 3 * vertices * (k + 1));
    frame.set(basis);
    const w = weightRows[k];
    for (let j = 0; j < t; ++j) {
      const wj = f(w[j]);
      if (wj === 0) continue;  // keeps a one-hot frame exact: base + 1 * delta
      const d = targets[j];
      for (let i = 0; i < frame.length; ++i) frame[i] = f(frame[i] + f(wj * d[i]));
    }
  }
  return { frames, vertices, positions };
}

// Natural order: runs of digits compare as numbers.
export function naturalCompare(a, b) {
  const re = /(\d+)|(\D+)/g;
  const pa = a.match(re) ?? [], pb = b.match(re) ?? [];
  for (let i = 0; i < Math.min(pa.length, pb.length); ++i) {
    const x = pa[i], y = pb[i];
    if (/^\d/.test(x) && /^\d/.test(y)) {
      const d = BigInt(x) - BigInt(y);
      if (d !== 0n) return d < 0n ? -1 : 1;
    } else if (x !== y) {
      return x < y ? -1 : 1;
    }
  }
  return pa.length - pb.length;
}

function objVertices(text, name) {
  const out = [];
  for (const line of text.split('\n')) {
    if (line.length > 2 && line[0] === 'v' && (line[1] === ' ' || line[1] === '\t')) {
      const p = line.trim().split(/\s+/);
      if (p.length < 4) fail(name, `bad vertex line "${line.trim()}"`);
      out.push(Number.parseFloat(p[1]), Number.parseFloat(p[2]), Number.parseFloat(p[3]));
    }
  }
  return out;
}

// files: [{ name, buffer }] of OBJ files, one per frame.
export function readObjSequence(files) {
  const sorted = [...files].sort((a, b) => naturalCompare(a.name, b.name));
  const decoder = new TextDecoder();
  let vertices = -1, positions = null;
  sorted.forEach((file, k) => {
    const v = objVertices(decoder.decode(file.buffer), file.name);
    if (vertices < 0) {
      vertices = v.length / 3;
      positions = new Float32Array(sorted.length * v.length);
    } else if (v.length !== 3 * vertices) {
      fail(file.name, `${v.length / 3} vertices, the first frame has ${vertices}`);
    }
    positions.set(v, k * 3 * vertices);  // Float32Array rounds each double to float32
  });
  if (vertices <= 0) fail(sorted[0]?.name ?? 'OBJ sequence', 'no vertices');
  return { frames: sorted.length, vertices, positions };
}

// files: [{ name, buffer }]: one .pc2/.mdd/.glb/.gltf, or several .obj.
export async function readReference(files, { GLTFLoader } = {}) {
  const ext = (n) => n.slice(n.lastIndexOf('.') + 1).toLowerCase();
  if (files.length > 1 || ext(files[0].name) === 'obj') {
    if (!files.every((f) => ext(f.name) === 'obj')) fail(files[0].name, 'pick one original, or several .obj files');
    return readObjSequence(files);
  }
  const { name, buffer } = files[0];
  switch (ext(name)) {
    case 'pc2': return readPc2(buffer, name);
    case 'mdd': return readMdd(buffer, name);
    case 'glb':
    case 'gltf': return readGltf(buffer, name, GLTFLoader);
    default: fail(name, 'the viewer reads .pc2, .mdd, .glb, .gltf or several .obj as the original');
  }
}
