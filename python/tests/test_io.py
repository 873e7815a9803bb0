"""read and write for every format the tool reads, and the metrics."""

import math
import warnings

import numpy as np
import pytest

import meshseq
from conftest import data_file


@pytest.mark.parametrize("name", ["a.pc2", "a.mdd", "a.glb", "a.gltf", "frames/", "p/f_%03d.obj"])
def test_every_format_reads_back_exactly(tmp_path, grid, name):
    positions, faces = grid
    mesh = str(tmp_path / "mesh.obj")
    meshseq.write(mesh, positions[:1], faces)
    path = f"{tmp_path}/{name}"  # (pathlib would drop the trailing / of a new folder)
    meshseq.write(path, positions, faces)
    cache = name.endswith((".pc2", ".mdd"))
    back, back_faces = meshseq.read(path, mesh=mesh if cache else "")
    assert back.dtype == np.float32 and back.tobytes() == positions.tobytes()
    assert np.array_equal(back_faces, faces)
    if cache:
        assert meshseq.read(path)[1] is None


def test_single_obj_is_one_frame(tmp_path, grid):
    positions, faces = grid
    meshseq.write(str(tmp_path / "one.obj"), positions[4:5], faces)
    back, back_faces = meshseq.read(str(tmp_path / "one.obj"))
    assert back.shape == (1, 63, 3) and np.array_equal(back[0], positions[4])
    assert np.array_equal(back_faces, faces)


def test_msq_reads_as_decoded(tmp_path, grid):
    positions, faces = grid
    data = meshseq.encode(positions, faces, kg=1.0)
    (tmp_path / "g.msq").write_bytes(data)
    back, back_faces = meshseq.read(str(tmp_path / "g.msq"))
    decoded, decoded_faces = meshseq.decode(data)
    assert np.array_equal(back, decoded) and np.array_equal(back_faces, decoded_faces)


def test_notes_are_warnings(tmp_path, grid):
    positions, faces = grid
    meshseq.write(str(tmp_path / "a.glb"), positions, faces)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        meshseq.read(str(tmp_path / "a.glb"), mesh=str(tmp_path / "ignored.obj"))
    assert len(caught) == 1 and "ignored.obj" in str(caught[0].message)


def test_metrics_known_values(grid):
    positions, _ = grid
    assert meshseq.kg_error(positions, positions) == 0.0
    assert meshseq.rmse(positions, positions) == 0.0
    assert math.isinf(meshseq.psnr(positions, positions))
    shifted = positions.copy()
    shifted[:, :, 0] += np.float32(0.25)
    m = meshseq.error_metrics(positions, shifted)
    assert m["rmse"] == pytest.approx(0.25, rel=1e-5)
    assert m["max_abs_error"] == pytest.approx(0.25, rel=1e-5)
    # KG by its definition, in float64.
    g = positions.astype(np.float64)
    e = g - shifted.astype(np.float64)
    spread = g - g.mean(axis=1, keepdims=True)
    assert m["kg_error_percent"] == pytest.approx(100 * np.linalg.norm(e) / np.linalg.norm(spread), rel=1e-9)
    diagonal = np.linalg.norm(g[0].max(axis=0) - g[0].min(axis=0))
    assert m["psnr_db"] == pytest.approx(20 * math.log10(diagonal / m["rmse"]), rel=1e-9)
    assert meshseq.kg_error(positions, shifted) == m["kg_error_percent"]
    assert meshseq.max_abs_error(positions, shifted) == m["max_abs_error"]


def test_every_real_format(tmp_path):
    """The real sequences read as the tool reads them: a point cache with its
    mesh, and an OBJ sequence."""
    pc2 = data_file("chicken/chicken.pc2")
    positions, faces = meshseq.read(pc2, mesh=data_file("chicken/chicken.obj"))
    out = str(tmp_path / "chicken.glb")
    meshseq.write(out, positions, faces)
    back, back_faces = meshseq.read(out)
    assert back.tobytes() == positions.tobytes() and np.array_equal(back_faces, faces)
    cow = data_file("cow-obj-sequence")
    frames, cow_faces = meshseq.read(cow)
    assert frames.ndim == 3 and frames.shape[2] == 3 and cow_faces.shape[1] == 3
