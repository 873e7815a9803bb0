"""meshseq: compression of animated triangle meshes with fixed connectivity.

An animation is one face list and many frames of vertex positions:

    positions  numpy float32 array (frames, vertices, 3)
    faces      numpy integer array (faces, 3) of vertex indices

    import meshseq
    positions, faces = meshseq.read("walk.pc2", mesh="walk.obj")
    data = meshseq.encode(positions, faces, kg=0.5)      # bytes of a .msq
    decoded, decoded_faces = meshseq.decode(data)
    print(len(data), meshseq.kg_error(positions, decoded))

meshseq.Decoder(data) decodes GOF by GOF or frame by frame. Every failure
raises meshseq.Error with the library's one-line message.
"""

from __future__ import annotations

import dataclasses
from typing import Iterator, Tuple

import numpy as np

from ._meshseq import Error, __version__, decode, encode, error_metrics, read, write
from ._meshseq import _Decoder

__all__ = [
    "Decoder",
    "Error",
    "Header",
    "__version__",
    "decode",
    "encode",
    "error_metrics",
    "kg_error",
    "max_abs_error",
    "psnr",
    "read",
    "rmse",
    "write",
]


@dataclasses.dataclass(frozen=True)
class Header:
    """What a .msq file's header says (meshseq.Decoder.header)."""

    format_version: int
    frame_count: int
    vertex_count: int
    face_count: int
    frame_rate: float  # frames per second, 0 if unknown
    start_time: float
    profile: str  # "default" or "paper"
    transform: str  # "klt" (windows of a trajectory KLT) or "lifting" (GOFs)
    gof_size: int  # frames per GOF or window; the last may be shorter
    gof_count: int
    levels: int
    clusters: int
    compensation: bool
    bbox_diagonal: float  # of the first frame
    bytes: int  # of the file

    @property
    def bpvf(self) -> float:
        """Bits per vertex per frame of the whole file."""
        return 8.0 * self.bytes / (self.vertex_count * self.frame_count)


class Decoder:
    """A .msq file in memory, decoded GOF by GOF or frame by frame.

    data: bytes (read in place) or any buffer (copied); name: how messages
    call it; threads: 0 one per core, 1 the calling thread alone. Opening
    reads the header, the faces and the index and decodes nothing yet. Reading in order
    decodes each group of frames (GOF) once; a jump to frame k decodes what
    its GOF depends on first.

        dec = meshseq.Decoder(open("walk.msq", "rb").read())
        dec.header.frame_count, dec.faces.shape
        for frame in dec:              # (vertices, 3) float32, in order
            ...
        for first, frames in dec.gofs():   # (frames_in_gof, vertices, 3)
            ...
        dec[10], dec.frame(-1), dec.gof(2), dec.frames()

    A Decoder may be shared by threads (calls are serialized).
    """

    def __init__(self, data, *, threads: int = 0, name: str = "memory"):
        self._d = _Decoder(data, threads, name)
        self.header = Header(**self._d.header())

    @property
    def faces(self) -> np.ndarray:
        """The triangles, uint32 (faces, 3), a read-only view (in the coder's
        order; each keeps its orientation)."""
        return self._d.faces()

    def __len__(self) -> int:
        return self.header.frame_count

    def _index(self, k: int) -> int:
        n = self.header.frame_count
        if not isinstance(k, (int, np.integer)):
            raise TypeError(f"frame indices are integers, not {type(k).__name__}")
        k = int(k)
        if k < -n or k >= n:
            raise IndexError(f"frame {k} of {n}")
        return k + n if k < 0 else k

    def frame(self, k: int) -> np.ndarray:
        """Frame k (negative counts from the end): float32 (vertices, 3)."""
        return self._d.frame(self._index(k))

    __getitem__ = frame

    def __iter__(self) -> Iterator[np.ndarray]:
        """Every frame in order, each float32 (vertices, 3)."""
        for first, frames in self.gofs():
            yield from frames

    def gof(self, g: int) -> Tuple[int, np.ndarray]:
        """GOF g: (its first frame, float32 (frames_in_gof, vertices, 3))."""
        if not isinstance(g, (int, np.integer)) or not 0 <= g < self.header.gof_count:
            raise IndexError(f"GOF {g} of {self.header.gof_count}")
        return int(g) * self.header.gof_size, self._d.gof(int(g))

    def gofs(self) -> Iterator[Tuple[int, np.ndarray]]:
        """Every GOF in order, as gof() gives them."""
        for g in range(self.header.gof_count):
            yield self.gof(g)

    def frames(self) -> np.ndarray:
        """Every frame: float32 (frames, vertices, 3)."""
        return self._d.all_frames()

    def __repr__(self) -> str:
        h = self.header
        return (f"<meshseq.Decoder {h.frame_count} frames x {h.vertex_count} vertices, "
                f"{h.face_count} faces, {h.profile} profile, {h.bytes} bytes>")


def kg_error(reference, test) -> float:
    """KG error in percent: 100 ||G - G'|| / ||G - E(G)||, E(G) holding each
    frame's mean position (reference and test: float arrays (frames,
    vertices, 3) of one shape)."""
    return error_metrics(reference, test)["kg_error_percent"]


def rmse(reference, test) -> float:
    """Root mean square Euclidean distance between corresponding vertices."""
    return error_metrics(reference, test)["rmse"]


def max_abs_error(reference, test) -> float:
    """The largest absolute coordinate difference."""
    return error_metrics(reference, test)["max_abs_error"]


def psnr(reference, test) -> float:
    """20 log10(bounding-box diagonal of the first reference frame / rmse) in
    dB; inf for identical sequences."""
    return error_metrics(reference, test)["psnr_db"]
