"""Bad input through Python: wrong shapes and dtypes, bad options, empty,
truncated and corrupted bytes. Always meshseq.Error with the library's one
line, never a crash."""

import numpy as np
import pytest

import meshseq

CODES = {"invalid argument", "i/o error", "corrupt", "truncated", "unsupported", "limit exceeded", "out of memory"}


def raises(match, code="invalid argument"):
    class Check:
        def __enter__(self):
            self.ctx = pytest.raises(meshseq.Error, match=match)
            self.info = self.ctx.__enter__()
            return self.info

        def __exit__(self, *exc):
            done = self.ctx.__exit__(*exc)
            assert self.info.value.code == code, (self.info.value.code, str(self.info.value))
            assert "\n" not in str(self.info.value)
            return done

    return Check()


def test_error_is_an_exception_with_a_code():
    assert issubclass(meshseq.Error, Exception)
    assert meshseq.Error.__module__ == "meshseq"
    assert "code" in meshseq.Error.__doc__


def test_wrong_shapes_and_dtypes(grid):
    positions, faces = grid
    with raises(r"positions must have shape \(frames, vertices, 3\), not \(40, 63\)"):
        meshseq.encode(positions[:, :, 0], faces)
    with raises(r"not \(40, 63, 2\)"):
        meshseq.encode(positions[:, :, :2], faces)
    with raises(r"not \(63, 3\)"):
        meshseq.encode(positions[0], faces)
    with raises("floating-point array .*not int64"):
        meshseq.encode(positions.astype(np.int64), faces)
    with raises("floating-point array .*not bool"):
        meshseq.encode(positions > 0, faces)
    with raises("numpy array"):
        meshseq.encode(object(), faces)
    with raises(r"faces must have shape \(faces, 3\), not \(96, 2\)"):
        meshseq.encode(positions, faces[:, :2])
    with raises("faces must be an integer array, not float32"):
        meshseq.encode(positions, faces.astype(np.float32))
    bad = faces.astype(np.int64)
    bad[5, 1] = -1
    with raises("face 5 references vertex -1 but there are 63 vertices"):
        meshseq.encode(positions, bad)
    bad[5, 1] = 63
    with raises("face 5 references vertex 63"):
        meshseq.encode(positions, bad)
    with raises("nothing to encode"):
        meshseq.encode(positions[:0], faces)
    nan = positions.copy()
    nan[3, 7, 1] = np.nan
    with raises("frame 3: vertex 7: coordinate nan is not finite"):
        meshseq.encode(nan, faces)
    with raises("differ in shape"):
        meshseq.kg_error(positions, positions[:3])
    with raises("must have shape"):
        meshseq.rmse(positions, positions[0])


def test_bad_options(grid):
    positions, faces = grid
    with raises("cannot be combined"):
        meshseq.encode(positions, faces, kg=1.0, bpvf=4.0)
    with raises("--kg 0 is out of range"):
        meshseq.encode(positions, faces, kg=0.0)
    with raises("--bpvf nan is out of range"):
        meshseq.encode(positions, faces, bpvf=float("nan"))
    with raises('profile must be "default" or "paper", not "fast"'):
        meshseq.encode(positions, faces, profile="fast")
    with raises("rate_plan must be"):
        meshseq.encode(positions, faces, rate_plan="frame")
    with raises("must be a multiple of 2"):
        meshseq.encode(positions, faces, gof=12, transform="lifting")
    with raises("gof -8 is out of range"):
        meshseq.encode(positions, faces, gof=-8)
    with raises("clusters 65 is out of range"):
        meshseq.encode(positions, faces, clusters=65)
    with raises("threads -1 is out of range"):
        meshseq.decode(b"", threads=-1)
    with pytest.raises(TypeError):
        meshseq.encode(positions, faces, kg="1")


def test_damaged_bytes(grid):
    positions, faces = grid
    data = meshseq.encode(positions, faces, gof=8, levels=3, kg=1.0, transform="lifting")
    expected, _ = meshseq.decode(data)
    with raises("empty.msq", code="truncated"):
        meshseq.decode(b"", name="empty.msq")
    with raises("data must be bytes or a buffer .*not int"):
        meshseq.decode(12)
    with raises("data must be bytes or a buffer .*not str"):
        meshseq.Decoder("walk.msq")
    failures = 0
    for n in list(range(0, 200, 7)) + list(range(200, len(data), 97)):
        with pytest.raises(meshseq.Error) as e:
            meshseq.decode(data[:n], name="cut.msq")
        assert e.value.code in CODES and str(e.value).startswith("cut.msq"), str(e.value)
        failures += 1
    assert failures > 10
    for i in range(0, len(data), max(1, len(data) // 150)):
        bad = bytearray(data)
        bad[i] ^= 0x41
        try:
            decoded, _ = meshseq.decode(bytes(bad), name="bad.msq")
        except meshseq.Error as e:
            assert e.code in CODES and str(e).startswith("bad.msq"), str(e)
        else:
            assert np.isfinite(decoded).all()
    # A damaged GOF through the Decoder: the GOFs before it decode, it fails
    # naming the file and the place.
    bad = bytearray(data)
    bad[int(0.7 * len(bad))] ^= 0xFF
    dec = meshseq.Decoder(bytes(bad), name="gof.msq")
    assert np.array_equal(dec.gof(0)[1], expected[:8])
    with pytest.raises(meshseq.Error, match=r"^gof\.msq: (offset|GOF) \d+") as e:
        for g in range(dec.header.gof_count):
            dec.gof(g)
    assert e.value.code == "corrupt"


def test_read_write_errors(tmp_path, grid):
    positions, faces = grid
    with raises("missing.pc2", code="i/o error"):
        meshseq.read(str(tmp_path / "missing.pc2"))
    with raises("cannot tell the format"):
        meshseq.read(str(tmp_path / "notes.txt"))
    with raises(r"\.msq"):
        meshseq.write(str(tmp_path / "out.msq"), positions, faces)
    path = tmp_path / "a.pc2"
    path.write_bytes(b"keep")
    with raises("a.pc2: output exists"):
        meshseq.write(str(path), positions)
    assert path.read_bytes() == b"keep"
    meshseq.write(str(path), positions, overwrite=True)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 5])
    with pytest.raises(meshseq.Error) as e:
        meshseq.read(str(path))
    assert "a.pc2" in str(e.value) and e.value.code in CODES
    with raises("needs|faces|connectivity"):
        meshseq.write(str(tmp_path / "x.glb"), positions, None)
    assert not (tmp_path / "x.glb").exists()
