"""A minimal PNG encoder for the figures (8-bit RGB, no row filter, one zlib stream).

Pillow's PNG encoder tries every row filter on every row, which took about as long as
drawing a figure (``summary.png``: ~50 ms for 1430 x 880 pixels). The figures are flat
colour on white, so unfiltered rows compress about as well (within ~10 %), and
:func:`zlib.compress` at level 1 does it in a third of the time, with the GIL released.
The file is a standard PNG (signature, ``IHDR``, ``pHYs`` with the resolution,
``tEXt`` naming the writer, one ``IDAT``, ``IEND``; RFC 2083) that any reader opens.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: zlib level of the image data (1: fastest; level 6 makes the figures ~10 % smaller at 3x the time).
COMPRESS_LEVEL = 1
_INCH_M = 0.0254


def _chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def encode_png(pixels: np.ndarray, *, dpi: float | None = None, software: str = "fw-nmpc-harness",
               level: int = COMPRESS_LEVEL) -> bytes:
    """PNG bytes of an image.

    Parameters
    ----------
    pixels : array, shape (H, W, 3) or (H, W, 4), uint8
        Rows from the top; an alpha channel (the Agg canvas's RGBA buffer) is dropped,
        so the figure must be opaque.
    dpi : float, optional
        Resolution stored in ``pHYs`` (pixels per inch; stored per metre).
    software : str
        ``tEXt`` ``Software`` entry.
    level : int
        zlib compression level, 0 to 9.
    """
    a = np.asarray(pixels)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"encode_png needs an (H, W, 3|4) uint8 array, got {a.dtype} {a.shape}")
    h, w = a.shape[:2]
    rows = np.empty((h, 1 + 3 * w), dtype=np.uint8)
    rows[:, 0] = 0  # filter byte: none
    rgb = rows[:, 1:].reshape(h, w, 3)
    for ch in range(3):  # a channel at a time: 4x faster than one (H, W, 3) strided copy
        rgb[:, :, ch] = a[:, :, ch]
    out = [SIGNATURE, _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))]
    if dpi:
        ppm = round(dpi / _INCH_M)
        out.append(_chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)))
    out.append(_chunk(b"tEXt", b"Software\0" + software.encode("latin-1")))
    out.append(_chunk(b"IDAT", zlib.compress(rows.data, level)))
    out.append(_chunk(b"IEND", b""))
    return b"".join(out)


def write_png(pixels: np.ndarray, path: str | Path, *, dpi: float | None = None) -> Path:
    """Write :func:`encode_png` of ``pixels`` to ``path`` (not atomic: wrap in
    :func:`harness.atomic.atomic_path` for that)."""
    path = Path(path)
    path.write_bytes(encode_png(pixels, dpi=dpi))
    return path
