"""Portable float maps (``.pfm``): ``PF`` (RGB) or ``Pf`` (grey), width, height, scale, float32 rows.

Format (Debevec's / netpbm's description): ASCII header "PF" or "Pf", whitespace, width, height,
whitespace, a scale whose sign gives the byte order (negative = little-endian) and whose magnitude
is a scale factor, one whitespace character, then width·height·channels float32 values, rows from
the **bottom** of the image to the top. We return rows top to bottom and ignore the magnitude of
the scale (reported by `read_pfm`).
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import ImageFileError
from ._atomic import atomic_write, read_bytes

__all__ = ["read_pfm", "write_pfm", "encode_pfm"]

_HEADER = re.compile(rb"\A(PF|Pf)\s+(\d{1,9})\s+(\d{1,9})\s+([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s")
_MAX_HEADER = 256


def read_pfm(path):
    """Read a PFM file: ``(pixels, scale)`` with pixels float32 H x W x 3 (or H x W x 1).

    Raises
    ------
    ImageFileError
        Bad magic or header, zero size, a zero or non-finite scale, or fewer bytes than the
        header promises.
    """
    data = read_bytes(path)
    m = _HEADER.match(data[:_MAX_HEADER])
    if not m:
        if not data[:2] in (b"PF", b"Pf"):
            raise ImageFileError(path, "not a PFM file (no 'PF' or 'Pf' magic)")
        raise ImageFileError(path, "bad PFM header (want 'PF|Pf', width, height, scale)")
    magic, w, h, scale = m.groups()
    w, h = int(w), int(h)
    try:
        scale = float(scale)
    except ValueError:  # pragma: no cover - the regex admits only numbers
        raise ImageFileError(path, "bad PFM scale") from None
    if w < 1 or h < 1:
        raise ImageFileError(path, f"image size must be positive, got {w} x {h}")
    if scale == 0.0 or not np.isfinite(scale):
        raise ImageFileError(path, f"PFM scale must be a non-zero number, got {scale}")
    ch = 3 if magic == b"PF" else 1
    start = m.end()
    need = w * h * ch * 4
    if len(data) - start < need:
        raise ImageFileError(path, f"truncated: {w} x {h} x {ch} floats need {need} bytes, "
                                   f"file has {len(data) - start}")
    dt = np.dtype("<f4" if scale < 0 else ">f4")
    px = np.frombuffer(data, dtype=dt, count=w * h * ch, offset=start).reshape(h, w, ch)
    return np.ascontiguousarray(px[::-1]).astype(np.float32), scale


def encode_pfm(array) -> bytes:
    """PFM bytes (little-endian, scale -1) of float ``H x W x 3``, ``H x W x 1`` or ``H x W``."""
    a = np.asarray(array, dtype=np.float32)
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[-1] not in (1, 3) or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"a PFM image must be H x W x 3 or H x W x 1, got shape {np.shape(array)}")
    h, w, c = a.shape
    head = f"{'PF' if c == 3 else 'Pf'}\n{w} {h}\n-1.0\n".encode("ascii")
    return head + np.ascontiguousarray(a[::-1]).astype("<f4").tobytes()


def write_pfm(path, array, overwrite=False):
    """Write a PFM file atomically (bottom-to-top rows, little-endian)."""
    try:
        blob = encode_pfm(array)
    except (ValueError, TypeError) as exc:
        raise ImageFileError(path, f"cannot write this array: {exc}") from None
    return atomic_write(path, blob, overwrite)
