// The page of gltf_playback.test.mjs: what three.js makes of a meshseq glTF.
// window.meshseqGltf.load(url) loads it with GLTFLoader (MeshoptDecoder for
// EXT_meshopt_compression) and starts its animation on an AnimationMixer;
// positions(times) sets the mixer to each time and reads back, for the one
// mesh shown (a non-degenerate world matrix: meshseq shows one node per frame
// range), the vertices three.js computes (Mesh.getVertexPosition: base plus
// the morph targets at the current influences, then the world matrix), as
// base64 float32; render(time) draws that frame.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';

let gltf = null, mixer = null, meshes = [], renderer = null;

function shownMesh() {
  const shown = meshes.filter((m) => m.matrixWorld.determinant() !== 0);
  if (shown.length !== 1) throw new Error(`${shown.length} meshes shown`);
  return shown[0];
}

function setTime(t) {
  mixer.setTime(t);
  gltf.scene.updateMatrixWorld(true);
}

function base64(floats) {
  const bytes = new Uint8Array(floats.buffer);
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

window.meshseqGltf = {
  async load(url) {
    const loader = new GLTFLoader();
    loader.setMeshoptDecoder(MeshoptDecoder);
    gltf = await loader.loadAsync(url);
    mixer = new THREE.AnimationMixer(gltf.scene);
    meshes = [];
    gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
    const clip = gltf.animations[0];
    if (clip) {
      const action = mixer.clipAction(clip);
      action.setLoop(THREE.LoopOnce);
      action.clampWhenFinished = true;
      action.play();
    }
    setTime(0);
    return {
      meshes: meshes.length,
      targets: meshes.map((m) => (m.morphTargetInfluences ? m.morphTargetInfluences.length : 0)),
      vertices: meshes[0].geometry.attributes.position.count,
      duration: clip ? clip.duration : 0,
      quantized: (meshes[0].geometry.morphAttributes.position ?? []).map((a) => a.normalized),
    };
  },

  positions(times) {
    const out = [];
    const v = new THREE.Vector3();
    for (const t of times) {
      setTime(t);
      const mesh = shownMesh();
      const n = mesh.geometry.attributes.position.count;
      const xyz = new Float32Array(3 * n);
      for (let i = 0; i < n; ++i) {
        mesh.getVertexPosition(i, v);
        v.applyMatrix4(mesh.matrixWorld);
        xyz[3 * i] = v.x;
        xyz[3 * i + 1] = v.y;
        xyz[3 * i + 2] = v.z;
      }
      out.push(base64(xyz));
    }
    return out;
  },

  render(t) {
    const canvas = document.getElementById('canvas');
    if (!renderer) {
      renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
      renderer.setClearColor(0x202328);
    }
    setTime(t);
    const scene = new THREE.Scene();
    scene.add(gltf.scene);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x303030, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 2.2);
    sun.position.set(1, 2, 1.5);
    scene.add(sun);
    for (const m of meshes) {
      m.material = new THREE.MeshStandardMaterial({ color: 0xd9b38c, roughness: 0.65, metalness: 0, flatShading: true });
    }
    // Frame the shown mesh as three.js places it at time t.
    const mesh = shownMesh();
    const box = new THREE.Box3();
    const v = new THREE.Vector3();
    for (let i = 0; i < mesh.geometry.attributes.position.count; ++i) {
      mesh.getVertexPosition(i, v);
      box.expandByPoint(v.applyMatrix4(mesh.matrixWorld));
    }
    const center = box.getCenter(new THREE.Vector3());
    const radius = box.getSize(new THREE.Vector3()).length() / 2;
    const camera = new THREE.PerspectiveCamera(35, canvas.width / canvas.height, radius / 100, radius * 100);
    camera.position.copy(center).add(new THREE.Vector3(1.2, 0.6, 2.2).normalize().multiplyScalar(radius * 3.2));
    camera.lookAt(center);
    // Bounding spheres follow the morph: three.js culls with the base's.
    for (const m of meshes) m.frustumCulled = false;
    renderer.render(scene, camera);
    return { center: center.toArray(), radius };
  },
};
window.meshseqGltfReady = true;
