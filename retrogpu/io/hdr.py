"""Radiance ``.hdr`` / ``.pic`` files (RGBE, Greg Ward), read and written without numba.

Facts used (Radiance ``src/common/color.c`` ``setcolr``/``colr_color``, ``header.c``,
``resolu.h``, ``fwritecolrs``/``freadcolrs``; summarized in hdr-techniques §7):

* Header: first line starts with ``#?`` (``#?RADIANCE``), then variable lines up to a blank line.
  ``FORMAT=32-bit_rle_rgbe`` (or ``32-bit_rle_xyze``); ``EXPOSURE=`` factors multiply.
* Resolution string: two (sign, axis, length) pairs; the first axis is the slow one.
  ``-Y H +X W`` is the standard orientation (scanlines top to bottom, pixels left to right);
  the other seven orientations are read and turned into that layout.
* Encode: d = max(r, g, b); d <= 1e-32 -> (0, 0, 0, 0); else m, e = frexp(d), each byte =
  trunc(c · m·256/d) (negative components 0), E = e + 128. Radiance does not clamp e + 128 > 255;
  we saturate to E = 255, bytes <= 255.
* Decode: E = 0 -> 0; else (byte + 0.5) · 2^(E − 136) (Radiance ``colr_color``); ``offset=0.0``
  gives Walter's ``rgbe.c`` decode. 1.0 encodes as (128, 128, 128, 129).
* Scanlines: the 1991 run-length scheme for 8 <= W <= 0x7fff (bytes 2, 2, W >> 8, W & 255, then
  four planes of packets: code > 128 is a run of code − 128 copies, otherwise code literals), the
  old scheme (a pixel (1, 1, 1, n) repeats the previous pixel n·256^k times, k counting
  consecutive run pixels) and flat pixels. Our writer emits the 1991 scheme (runs of at least 4,
  at most 127) where allowed, else flat pixels.

Limits: a file whose resolution claims more than 64 pixels per byte of pixel data is rejected
before any allocation (the densest single run Radiance writes, an old-style (1, 1, 1, 255), holds
63.75 pixels per byte).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import ImageFileError
from ._atomic import atomic_write, read_bytes

__all__ = ["float_to_rgbe", "rgbe_to_float", "read_hdr", "write_hdr", "HdrImage"]

#: Encode threshold: max component <= this gives a black pixel (Radiance ``setcolr``).
RGBE_TINY = 1e-32
#: Exponent bias of the E byte (Radiance COLXS = 128), and 8 mantissa bits.
RGBE_BIAS = 128
RGBE_MANT = 8
#: Radiance ``colr_color`` adds half a step when decoding.
RADIANCE_OFFSET = 0.5
MAX_HEADER = 1 << 20
MIN_RLE, MAX_RLE = 8, 0x7FFF
MINRUN = 4
MAX_RUN = 127
MAX_LITERAL = 128
MAX_PIXELS_PER_BYTE = 64
_FORMATS = ("32-bit_rle_rgbe", "32-bit_rle_xyze")
_RES = re.compile(rb"^([-+])([XY]) +(\d+) +([-+])([XY]) +(\d+)[ \t\r]*$")


def float_to_rgbe(rgb) -> np.ndarray:
    """float RGB (..., 3) -> RGBE bytes (..., 4) uint8, as Radiance's ``setcolr`` (float64 math).

    NaN and negative components give 0; +inf and values >= 2^128 saturate to E = 255.
    """
    c = np.asarray(rgb, dtype=np.float64)
    if c.shape[-1:] != (3,):
        raise ValueError(f"float_to_rgbe wants (..., 3), got shape {c.shape}")
    c = np.where(np.isnan(c) | (c < 0), 0.0, c)
    d = np.max(c, axis=-1)
    black = d <= RGBE_TINY
    fin = np.where(np.isfinite(d) & ~black, d, 1.0)
    m, e = np.frexp(fin)
    over = (e + RGBE_BIAS > 255) | ~np.isfinite(d)
    e = np.where(over, 255 - RGBE_BIAS, e)
    scale = np.where(over, np.ldexp(1.0, RGBE_MANT - (255 - RGBE_BIAS)), m * 256.0 / fin)
    with np.errstate(invalid="ignore", over="ignore"):
        b = np.floor(c * scale[..., None])
    b = np.clip(np.where(np.isnan(b), 0.0, b), 0, 255)
    out = np.empty(c.shape[:-1] + (4,), dtype=np.uint8)
    out[..., :3] = b.astype(np.uint8)
    out[..., 3] = (e + RGBE_BIAS).astype(np.uint8)
    out[black] = 0
    return out


def rgbe_to_float(rgbe, offset: float = RADIANCE_OFFSET) -> np.ndarray:
    """RGBE bytes (..., 4) -> float32 RGB (..., 3): (byte + offset)·2^(E − 136), E = 0 -> 0.

    ``offset=0.5`` is Radiance's ``colr_color``; ``offset=0.0`` is Walter's ``rgbe.c``. Exact in
    float32 for both.
    """
    b = np.asarray(rgbe)
    if b.shape[-1:] != (4,):
        raise ValueError(f"rgbe_to_float wants (..., 4), got shape {b.shape}")
    b = b.astype(np.int64)
    e = b[..., 3]
    f = np.ldexp(1.0, np.where(e == 0, 0, e - (RGBE_BIAS + RGBE_MANT)))
    v = (b[..., :3] + float(offset)) * f[..., None]
    v[e == 0] = 0.0
    return v.astype(np.float32)


@dataclass
class HdrImage:
    """A decoded Radiance file: ``pixels`` float32 H x W x 3 as stored (not divided by the
    exposure), ``rgbe`` the bytes H x W x 4, the product of the EXPOSURE lines, FORMAT, the
    header lines and the resolution string of the file."""

    pixels: np.ndarray
    rgbe: np.ndarray
    exposure: float = 1.0
    format: str = "32-bit_rle_rgbe"
    header: list = field(default_factory=list)
    orientation: str = "-Y +X"


def _parse_header(path, data):
    if not data.startswith(b"#?"):
        raise ImageFileError(path, "not a Radiance file (no '#?' magic on the first line)")
    end = data.find(b"\n\n", 0, MAX_HEADER)
    if end < 0:
        raise ImageFileError(path, "header has no blank line ending it (or is longer than 1 MiB)")
    lines = data[:end].split(b"\n")
    fmt = None
    exposure = 1.0
    for raw in lines[1:]:
        line = raw.decode("latin-1").strip()
        if line.startswith("FORMAT="):
            fmt = line[7:].strip()
            if fmt not in _FORMATS:
                raise ImageFileError(path, f"unsupported FORMAT={fmt} (want {' or '.join(_FORMATS)})")
        elif line.startswith("EXPOSURE="):
            try:
                ex = float(line[9:].strip())
            except ValueError:
                raise ImageFileError(path, f"bad EXPOSURE line {line!r}") from None
            if not np.isfinite(ex) or ex <= 0:
                raise ImageFileError(path, f"EXPOSURE must be a positive number, got {line!r}")
            exposure *= ex
    pos = end + 2
    nl = data.find(b"\n", pos, pos + 128)
    if nl < 0:
        raise ImageFileError(path, "missing or overlong resolution line after the header")
    m = _RES.match(data[pos:nl])
    if not m or m.group(2) == m.group(5):
        raise ImageFileError(path, f"bad resolution line {data[pos:nl][:64]!r}")
    s1, a1, n1, s2, a2, n2 = m.groups()
    n1, n2 = int(n1), int(n2)
    if n1 < 1 or n2 < 1:
        raise ImageFileError(path, f"image size must be positive, got {n1} x {n2}")
    lines_txt = [ln.decode("latin-1") for ln in lines]
    return (fmt or _FORMATS[0], exposure, lines_txt,
            (s1.decode(), a1.decode(), n1, s2.decode(), a2.decode(), n2), nl + 1)


def _read_new_rle(path, data, pos, width, out_row):
    """One 1991-RLE scanline at data[pos:] into out_row (width x 4 uint8); returns the new pos."""
    n = len(data)
    for plane in range(4):
        j = 0
        while j < width:
            if pos >= n:
                raise ImageFileError(path, "truncated run-length scanline")
            code = data[pos]
            pos += 1
            if code > MAX_LITERAL:
                count = code - MAX_LITERAL
                if j + count > width or pos >= n:
                    raise ImageFileError(path, "run overruns the scanline" if pos < n else "truncated run")
                out_row[j:j + count, plane] = data[pos]
                pos += 1
            else:
                count = code
                if j + count > width:
                    raise ImageFileError(path, "literal packet overruns the scanline")
                if pos + count > n:
                    raise ImageFileError(path, "truncated literal packet")
                out_row[j:j + count, plane] = np.frombuffer(data, np.uint8, count, pos)
                pos += count
            j += count
    return pos


def _read_old(path, data, pos, width, out_row, prev):
    """Flat or old-RLE pixels; ``prev`` is the last pixel before this scanline (or None)."""
    n = len(data)
    need = 4 * width
    if pos + need <= n:
        px = np.frombuffer(data, np.uint8, need, pos).reshape(width, 4)
        if not np.any((px[:, 0] == 1) & (px[:, 1] == 1) & (px[:, 2] == 1)):
            out_row[:] = px
            return pos + need
    j = 0
    shift = 0
    while j < width:
        if pos + 4 > n:
            raise ImageFileError(path, "truncated pixel data")
        r, g, b, e = data[pos], data[pos + 1], data[pos + 2], data[pos + 3]
        pos += 4
        if r == 1 and g == 1 and b == 1:
            count = e << shift
            if j == 0 and prev is None:
                raise ImageFileError(path, "old-style run with no pixel before it")
            if j + count > width:
                raise ImageFileError(path, "old-style run overruns the scanline")
            src = out_row[j - 1] if j > 0 else prev
            out_row[j:j + count] = src
            j += count
            shift += 8
            if shift > 24:
                raise ImageFileError(path, "old-style run count overflows")
        else:
            out_row[j] = (r, g, b, e)
            j += 1
            shift = 0
    return pos


def read_hdr(path) -> HdrImage:
    """Read a Radiance file into an `HdrImage` (standard orientation: row 0 top, column 0 left).

    Raises
    ------
    ImageFileError
        Naming the file and the defect (bad magic, header, resolution, truncated or overrunning
        scanlines, a size the file cannot hold).
    """
    data = read_bytes(path)
    fmt, exposure, header, (s1, a1, n1, s2, a2, n2), pos = _parse_header(path, data)
    remaining = len(data) - pos
    if n1 * n2 > MAX_PIXELS_PER_BYTE * max(remaining, 0):
        raise ImageFileError(path, f"{n2} x {n1} pixels cannot fit in {remaining} bytes of pixel data")
    rgbe = np.empty((n1, n2, 4), dtype=np.uint8)
    width = n2
    prev = None
    for row in range(n1):
        out_row = rgbe[row]
        if MIN_RLE <= width <= MAX_RLE and pos + 4 <= len(data) and data[pos] == 2 and data[pos + 1] == 2 \
                and not data[pos + 2] & 0x80:
            w = (data[pos + 2] << 8) | data[pos + 3]
            if w != width:
                raise ImageFileError(path, f"scanline {row} says width {w}, resolution says {width}")
            pos = _read_new_rle(path, data, pos + 4, width, out_row)
        else:
            pos = _read_old(path, data, pos, width, out_row, prev)
        prev = out_row[-1].copy()
    img = rgbe
    if a1 == "Y":  # scanlines are rows
        if s1 == "+":
            img = img[::-1]
        if s2 == "-":
            img = img[:, ::-1]
    else:  # scanlines are columns
        img = img.transpose(1, 0, 2)
        if s1 == "-":
            img = img[:, ::-1]
        if s2 == "+":
            img = img[::-1]
    img = np.ascontiguousarray(img)
    return HdrImage(rgbe_to_float(img), img, exposure, fmt, header, f"{s1}{a1} {s2}{a2}")


def _rle_plane(plane: np.ndarray, out: bytearray):
    """Append the 1991 run-length packets of one plane of one scanline."""
    n = plane.shape[0]
    change = np.flatnonzero(plane[1:] != plane[:-1]) + 1
    starts = [0] + change.tolist()
    ends = change.tolist() + [n]
    vals = plane.tolist()
    lit = 0

    def literals(a, b):
        while a < b:
            k = min(MAX_LITERAL, b - a)
            out.append(k)
            out.extend(bytes(vals[a:a + k]))
            a += k

    for s, e in zip(starts, ends):
        if e - s >= MINRUN:
            literals(lit, s)
            left = e - s
            while left > 0:
                k = min(MAX_RUN, left)
                if k < MINRUN and left != e - s:
                    # a short tail: emit as literals rather than a tiny run
                    out.append(k)
                    out.extend(bytes([vals[s]] * k))
                else:
                    out.append(MAX_LITERAL + k)
                    out.append(vals[s])
                left -= k
            lit = e
    literals(lit, n)


def encode_hdr(rgb, exposure=None, rle=True, software="retrogpu") -> bytes:
    """The bytes of a Radiance file for float RGB ``H x W x 3`` (standard ``-Y H +X W``)."""
    a = np.asarray(rgb)
    if a.ndim == 2:
        a = np.repeat(a[..., None], 3, axis=-1)
    if a.ndim != 3 or a.shape[-1] not in (3, 4) or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"a Radiance image must be H x W x 3, got shape {np.shape(rgb)}")
    rgbe = float_to_rgbe(a[..., :3])
    h, w = rgbe.shape[:2]
    head = ["#?RADIANCE", f"SOFTWARE={software}", "FORMAT=32-bit_rle_rgbe"]
    if exposure is not None:
        head.append(f"EXPOSURE={float(exposure):.9g}")
    out = bytearray(("\n".join(head) + f"\n\n-Y {h} +X {w}\n").encode("ascii"))
    if rle and MIN_RLE <= w <= MAX_RLE:
        for row in rgbe:
            out += bytes((2, 2, w >> 8, w & 0xFF))
            for p in range(4):
                _rle_plane(row[:, p], out)
    else:
        out += rgbe.tobytes()
    return bytes(out)


def write_hdr(path, rgb, overwrite=False, exposure=None, rle=True):
    """Write float RGB (``H x W x 3``) as a Radiance file, atomically.

    ``rle=False`` writes flat pixels. An existing file is kept unless ``overwrite``.
    """
    try:
        blob = encode_hdr(rgb, exposure=exposure, rle=rle)
    except (ValueError, TypeError) as exc:
        raise ImageFileError(path, f"cannot write this array: {exc}") from None
    return atomic_write(path, blob, overwrite)
