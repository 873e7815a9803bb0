# Run by blender_test.sh inside Blender (blender -b --factory-startup --python
# import_check.py -- FILE.glb EXPECTED.pc2 FPS TARGETS): imports a meshseq
# glTF basis file with Blender's own glTF importer, checks that the mesh has
# the basis shape key and TARGETS morph targets as shape keys, and compares
# the positions Blender evaluates (shape keys driven by the imported LINEAR
# weights, the object's transform) at several frames with meshseq's
# evaluation of the file (EXPECTED.pc2, from `meshseq convert`). glTF's +Y up
# is Blender's +Z: Blender (x, y, z) = glTF (x, -z, y). Exits 1 on a mismatch.
import struct
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
path, expected_path, fps, targets = argv[0], argv[1], float(argv[2]), int(argv[3])
# Relative to the largest coordinate: Blender keeps and blends shape keys in float32.
tolerance = 2e-5

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = round(fps)  # the importer puts key time t at frame t x fps
scene.render.fps_base = round(fps) / fps
# import_shading FLAT: the default (NORMALS) guesses flat faces with np.bool,
# which Debian's numpy 1.24 no longer has (Blender 3.4's importer fails).
bpy.ops.import_scene.gltf(filepath=path, import_shading="FLAT")
meshes = [o for o in scene.objects if o.type == "MESH"]
if len(meshes) != 1:
    sys.exit("blender_test: {} mesh objects imported".format(len(meshes)))
obj = meshes[0]
keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else []
if len(keys) != targets + 1:
    sys.exit("blender_test: {} shape keys, expected the basis and {} targets".format(len(keys), targets))

with open(expected_path, "rb") as f:
    data = f.read()
if data[:11] != b"POINTCACHE2":
    sys.exit("blender_test: {} is not a PC2".format(expected_path))
points, frames = struct.unpack_from("<i", data, 16)[0], struct.unpack_from("<i", data, 28)[0]
if len(obj.data.vertices) != points:
    sys.exit("blender_test: {} vertices in Blender, {} in the file".format(len(obj.data.vertices), points))

worst = 0.0
checked = sorted({0, 1, frames // 3, frames // 2 + 1, frames - 1})
for k in checked:
    scene.frame_set(k)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    expected = struct.unpack_from("<{}f".format(3 * points), data, 32 + 12 * points * k)
    scale = max(abs(x) for x in expected)
    diff = 0.0
    for i, v in enumerate(mesh.vertices):
        p = obj.matrix_world @ v.co
        x, y, z = expected[3 * i], expected[3 * i + 1], expected[3 * i + 2]
        diff = max(diff, abs(p.x - x), abs(p.y + z), abs(p.z - y))
    evaluated.to_mesh_clear()
    worst = max(worst, diff / scale)
    if diff > tolerance * scale:
        sys.exit("blender_test: frame {}: Blender and meshseq differ by {} (scale {})".format(k, diff, scale))
print("blender_test: Blender {} imported {}: {} shape keys, {} vertices; frames {} equal meshseq's evaluation "
      "within {:.2e} of the largest coordinate".format(bpy.app.version_string, path, len(keys), points,
                                                       checked, worst))
