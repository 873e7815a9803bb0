"""encode, decode and Decoder: round trips, options, the tool's bytes."""

import dataclasses
import subprocess
import threading

import numpy as np
import pytest

import meshseq
from conftest import binary, data_file, wave


def test_round_trip_within_the_target(grid):
    positions, faces = grid
    data = meshseq.encode(positions, faces, kg=0.5, transform="lifting", gof=16)
    assert isinstance(data, bytes)
    decoded, decoded_faces = meshseq.decode(data)
    assert decoded.dtype == np.float32 and decoded.shape == positions.shape
    assert decoded_faces.dtype == np.uint32 and decoded_faces.shape == faces.shape
    assert 0 < meshseq.kg_error(positions, decoded) <= 0.5 * 1.02
    # The same faces, each keeping its orientation (the coder's order).
    canon = lambda f: sorted(tuple(np.roll(t, -int(np.argmin(t)))) for t in f.tolist())
    assert canon(decoded_faces) == canon(faces)


def test_decoder_gof_by_gof_frame_by_frame_and_at_random(grid):
    positions, faces = grid
    data = meshseq.encode(positions, faces, kg=1.0, gof=8, levels=3, transform="lifting")
    whole, _ = meshseq.decode(data)
    dec = meshseq.Decoder(data, name="grid.msq")
    h = dec.header
    assert dataclasses.is_dataclass(h)
    assert (h.frame_count, h.vertex_count, h.face_count) == (40, 63, len(faces))
    assert (h.gof_size, h.gof_count, h.levels, h.profile) == (8, 5, 3, "default")
    assert h.bytes == len(data) and h.bpvf == pytest.approx(8 * len(data) / (40 * 63))
    assert len(dec) == 40
    firsts = []
    for first, frames in dec.gofs():
        firsts.append(first)
        assert np.array_equal(frames, whole[first : first + len(frames)])
    assert firsts == [0, 8, 16, 24, 32]
    assert np.array_equal(np.stack(list(dec)), whole)
    for k in (39, 3, 17, 0, -1, -40):
        assert np.array_equal(dec[k], whole[k])
    assert np.array_equal(dec.frames(), whole)
    assert np.array_equal(meshseq.decode(data, threads=1)[0], whole)
    with pytest.raises(IndexError):
        dec[40]
    with pytest.raises(IndexError):
        dec.gof(5)
    with pytest.raises(TypeError):
        dec["a"]
    assert "40 frames x 63 vertices" in repr(dec)


def test_faces_view_is_read_only_and_keeps_the_decoder_alive(grid):
    positions, faces = grid
    data = meshseq.encode(positions, faces)
    dec = meshseq.Decoder(data)
    view = dec.faces
    expected = view.copy()
    del dec
    import gc

    gc.collect()
    assert np.array_equal(view, expected)
    with pytest.raises(ValueError):
        view[0, 0] = 1


@pytest.mark.parametrize("buffer", [bytearray, memoryview, lambda b: np.frombuffer(b, np.uint8)])
def test_any_buffer_decodes_and_is_copied(grid, buffer):
    positions, faces = grid
    data = meshseq.encode(positions, faces, gof=8, levels=3, transform="lifting")
    expected, _ = meshseq.decode(data)
    raw = bytearray(data)
    source = buffer(raw) if buffer is not bytearray else raw
    dec = meshseq.Decoder(source)
    raw[:] = bytes(len(raw))  # changing the caller's buffer does not reach the decoder
    assert np.array_equal(dec.frames(), expected)


def test_strided_buffers_are_refused(grid):
    positions, faces = grid
    data = np.frombuffer(meshseq.encode(positions, faces) * 2, np.uint8)
    with pytest.raises(meshseq.Error, match="contiguous buffer"):
        meshseq.Decoder(data[::2])
    with pytest.raises(meshseq.Error, match="contiguous buffer"):
        meshseq.decode(memoryview(data)[::2])


def test_options_reach_the_file(grid):
    positions, faces = grid
    paper = meshseq.Decoder(meshseq.encode(positions, faces, profile="paper", gof=16, clusters=2)).header
    assert (paper.profile, paper.gof_size, paper.clusters, paper.compensation) == ("paper", 16, 2, True)
    plain = meshseq.Decoder(meshseq.encode(positions, faces, compensation=False, levels=2, gof=4, transform="lifting")).header
    assert (plain.compensation, plain.levels, plain.gof_size) == (False, 2, 4)
    whole = meshseq.Decoder(meshseq.encode(positions, faces, gof=0, transform="lifting")).header
    assert whole.gof_count == 1 and whole.gof_size == 40
    rated = meshseq.encode(positions, faces, bpvf=6.0)
    assert 8 * len(rated) / positions[:, :, 0].size == pytest.approx(6.0, rel=0.1)
    fine = meshseq.encode(positions, faces, quality=14)
    coarse = meshseq.encode(positions, faces, quality=6)
    assert len(fine) > len(coarse)
    assert meshseq.Decoder(meshseq.encode(positions, faces, frame_rate=24.0)).header.frame_rate == 24.0
    # Without the vertex order the file is smaller and decodes consistently
    # in the coder's order: the same positions, permuted.
    kept = meshseq.encode(positions, faces, quality=12)
    dropped = meshseq.encode(positions, faces, quality=12, keep_vertex_order=False)
    assert len(dropped) < len(kept)
    a, _ = meshseq.decode(kept)
    b, _ = meshseq.decode(dropped)
    assert np.array_equal(np.sort(a[0], axis=0), np.sort(b[0], axis=0))


def test_inputs_converted_only_when_needed(grid):
    positions, faces = grid
    reference = meshseq.encode(positions, faces)
    assert meshseq.encode(positions.astype(np.float64), faces.astype(np.int64)) == reference
    assert meshseq.encode(np.asfortranarray(positions), faces.astype(np.int32)) == reference
    assert meshseq.encode(positions.tolist(), faces.tolist()) == reference
    # Faces None: a point cloud.
    cloud = meshseq.Decoder(meshseq.encode(positions, None))
    assert cloud.header.face_count == 0 and cloud.faces.shape == (0, 3)


def test_the_bytes_are_the_tools(tmp_path, grid):
    tool = binary()
    positions, faces = grid
    meshseq.write(str(tmp_path / "g.pc2"), positions)
    meshseq.write(str(tmp_path / "g.obj"), positions[:1], faces)
    for args, kwargs in [
        (["--kg", "0.7", "--gof", "16"], dict(kg=0.7, gof=16)),
        (["--bpvf", "5", "--profile", "paper", "--no-compensation"], dict(bpvf=5.0, profile="paper", compensation=False)),
        (["--quality", "9", "--levels", "2", "--gof", "8", "--no-vertex-order"], dict(quality=9, levels=2, gof=8, keep_vertex_order=False)),
    ]:
        out = tmp_path / "tool.msq"
        subprocess.run(
            [tool, "encode", "-i", str(tmp_path / "g.pc2"), "--mesh", str(tmp_path / "g.obj"), "-o", str(out), "-y"] + args,
            check=True,
            capture_output=True,
        )
        theirs = out.read_bytes()
        ours = meshseq.encode(positions, faces, frame_rate=meshseq.Decoder(theirs).header.frame_rate, **kwargs)
        assert ours == theirs, args


def test_the_gil_is_released_and_encodes_are_independent(grid):
    positions, faces = grid
    results = [None] * 4

    def run(i):
        results[i] = meshseq.encode(positions, faces, kg=1.0, threads=1)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(results)) == 1 and results[0]


def test_chicken_round_trip():
    pc2 = data_file("chicken/chicken.pc2")
    obj = data_file("chicken/chicken.obj")
    positions, faces = meshseq.read(pc2, mesh=obj)
    assert positions.shape == (400, 3030, 3) and faces.shape == (5664, 3)
    data = meshseq.encode(positions, faces, kg=0.5)
    decoded, decoded_faces = meshseq.decode(data)
    assert decoded_faces.shape == faces.shape
    assert 0.45 < meshseq.kg_error(positions, decoded) <= 0.51
    assert 8 * len(data) / (400 * 3030) < 3.0


def test_version():
    assert meshseq.__version__.count(".") == 2
    tool = binary()
    out = subprocess.run([tool, "--version"], check=True, capture_output=True, text=True).stdout
    assert meshseq.__version__ in out


def test_docstrings():
    for name in meshseq.__all__:
        obj = getattr(meshseq, name)
        if callable(obj):
            assert obj.__doc__ and len(obj.__doc__) > 30, name
