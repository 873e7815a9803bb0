"""Shared fixtures of the Python tests (run by ctest as python_tests, with
PYTHONPATH=build/python; MESHSEQ_DATA_DIR and MESHSEQ_BINARY as for the
C++ tests)."""

import os
import pathlib

import numpy as np
import pytest


def wave(nx=9, ny=7, frames=40, seed=3):
    """A grid of nx x ny vertices folding and moving smoothly: (positions
    float32 (frames, nx ny, 3), faces uint32 (2 (nx-1)(ny-1), 3))."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    x = (i.ravel() / (nx - 1)).astype(np.float64)
    y = (j.ravel() / (ny - 1)).astype(np.float64)
    t = np.arange(frames)[:, None] * 0.12
    jitter = rng.uniform(-0.002, 0.002, size=(x.size, 3))
    positions = np.stack(
        [
            x + 0.05 * np.sin(3 * y + t) + jitter[:, 0],
            y + 0.03 * np.cos(2 * x - t) + jitter[:, 1],
            0.2 * np.sin(4 * x + 2 * y - t) * np.cos(0.5 * t) + jitter[:, 2],
        ],
        axis=-1,
    ).astype(np.float32)
    a = (j[:-1, :-1] * nx + i[:-1, :-1]).ravel()
    faces = np.concatenate(
        [np.stack([a, a + 1, a + nx + 1], 1), np.stack([a, a + nx + 1, a + nx], 1)]
    ).astype(np.uint32)
    return positions, faces


@pytest.fixture
def grid():
    return wave()


def data_file(relative):
    """A file of the real data folder, or skip the test saying which."""
    root = pathlib.Path(os.environ.get("MESHSEQ_DATA_DIR", ""))
    path = root / relative
    if not os.environ.get("MESHSEQ_DATA_DIR") or not path.exists():
        pytest.skip(f"real data not found: {relative} (set MESHSEQ_DATA_DIR to the folder of ../shared/data)")
    return str(path)


def binary():
    """The meshseq tool (MESHSEQ_BINARY), or skip."""
    path = os.environ.get("MESHSEQ_BINARY", "")
    if not path or not os.access(path, os.X_OK):
        pytest.skip(f"the meshseq binary is not built ({path or 'MESHSEQ_BINARY unset'})")
    return path
