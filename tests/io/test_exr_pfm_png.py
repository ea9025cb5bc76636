"""EXR (via the OpenEXR package), PFM and PNG: round trips, outside readers, errors."""

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

import retrogpu
from retrogpu import io
from retrogpu.texture import Texture

STUDIO = Path(retrogpu.__file__).parent / "data" / "hdri" / "studio.exr"


def test_studio_hdri_matches_openexr_package():
    import OpenEXR

    ours = io.read_image(STUDIO)
    with OpenEXR.File(str(STUDIO)) as f:  # interleaved "RGB" view, the package's default
        ref = np.asarray(f.channels()["RGB"].pixels)
    assert ours.shape == (512, 1024, 3) == ref.shape
    np.testing.assert_array_equal(ours.view(np.uint32), ref.astype(np.float32).view(np.uint32))
    assert abs(float(ours.max()) - 118.4) < 0.05  # hdr-techniques §10 item 14: studio max 118.4
    assert (STUDIO.parent / "LICENSE.txt").read_text().find("CC0") >= 0
    # the FP16 texture path reproduces numpy's IEEE half of those floats bit for bit
    tex = Texture.from_array(ours[:64, :128, :2], format="G16R16F")
    np.testing.assert_array_equal(tex.texels, ours[:64, :128, :2].astype(np.float16).view(np.uint16))


@pytest.mark.parametrize("dtype,ch", [(np.float16, 3), (np.float32, 4), (np.float32, 1), (np.float16, 4)])
def test_exr_round_trip_half_and_float(tmp_path, dtype, ch):
    import OpenEXR

    rng = np.random.default_rng(ch)
    a = (rng.normal(0, 100, (7, 9, ch))).astype(dtype)
    f = tmp_path / "x.exr"
    io.write_image(f, a)
    got = io.exr.read_exr(f, dtype=None)
    assert got.dtype == dtype
    np.testing.assert_array_equal(got, a)
    with OpenEXR.File(str(f), separate_channels=True) as g:
        names = sorted(g.channels())
    assert names == sorted({1: ["Y"], 3: list("RGB"), 4: list("RGBA")}[ch])


def test_exr_errors(tmp_path):
    f = tmp_path / "bad.exr"
    f.write_bytes(b"v/1\x01" + b"\0" * 50)
    with pytest.raises(retrogpu.ImageFileError, match="bad.exr"):
        io.read_image(f)
    with pytest.raises(retrogpu.ImageFileError):
        io.read_image(tmp_path / "missing.exr")


@given(st.integers(1, 6), st.integers(1, 6), st.sampled_from([1, 3]), st.integers(0, 99))
def test_pfm_round_trip(h, w, c, seed):
    import tempfile

    a = np.random.default_rng(seed).normal(0, 1e3, (h, w, c)).astype(np.float32)
    a.flat[0] = np.inf
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "x.pfm"
        io.write_image(p, a)
        blob = p.read_bytes()
        np.testing.assert_array_equal(io.read_image(p), a)
    # written bottom row first, little-endian, scale -1 (the format's definition)
    head = f"{'PF' if c == 3 else 'Pf'}\n{w} {h}\n-1.0\n".encode()
    assert blob.startswith(head)
    np.testing.assert_array_equal(np.frombuffer(blob[len(head):], "<f4").reshape(h, w, c), a[::-1])


def test_pfm_big_endian_and_scale(tmp_path):
    a = np.arange(6, dtype=np.float32).reshape(1, 2, 3)
    f = tmp_path / "be.pfm"
    f.write_bytes(b"PF 2 1 2.5\n" + a.astype(">f4").tobytes())
    px, scale = io.pfm.read_pfm(f)
    np.testing.assert_array_equal(px, a)
    assert scale == 2.5


def test_png_8bit_through_pillow(tmp_path):
    from PIL import Image

    a = np.random.default_rng(0).uniform(-0.2, 1.2, (5, 7, 3)).astype(np.float32)
    f = tmp_path / "x.png"
    io.write_image(f, a)
    codes = np.asarray(Image.open(f))
    want = np.rint(np.clip(a.astype(np.float64), 0, 1) * 255)  # exact for float32: no ties but 0.5
    np.testing.assert_array_equal(codes, want)
    np.testing.assert_array_equal(io.read_image(f), (codes / 255.0).astype(np.float32))


def test_png_16bit_grey_and_rgb_written_and_read(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(1)
    g = rng.integers(0, 65536, (4, 6, 1)).astype(np.uint16)
    f = tmp_path / "g.png"
    io.write_image(f, g, bits=16)
    np.testing.assert_array_equal(np.asarray(Image.open(f)), g[..., 0])  # Pillow reads I;16 exactly
    c = rng.integers(0, 65536, (4, 6, 3)).astype(np.uint16)
    f2 = tmp_path / "c.png"
    io.write_image(f2, c, bits=16)
    np.testing.assert_array_equal(np.asarray(Image.open(f2)), (c >> 8).astype(np.uint8))  # Pillow keeps MSBs
    codes, bits = io.png.png_codes(f2)
    assert bits == 16
    np.testing.assert_array_equal(codes, c)
    # Pillow-written 16-bit grey (its own filters) reads back exactly through our codec
    f3 = tmp_path / "pil.png"
    Image.fromarray(g[..., 0]).save(f3)
    np.testing.assert_array_equal(io.png.png_codes(f3)[0], g)


def _paeth_png(codes):
    """An independent 16-bit RGBA PNG writer using every filter type (PNG spec §9)."""
    h, w, c = codes.shape
    raw = codes.astype(">u2").view(np.uint8).reshape(h, w * c * 2).astype(int)
    bpp = 2 * c
    out = bytearray()
    prev = [0] * (w * bpp)
    for y in range(h):
        ft = y % 5
        line = raw[y].tolist()
        out.append(ft)
        for x in range(len(line)):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            cc = prev[x - bpp] if x >= bpp else 0
            if ft == 0:
                pred = 0
            elif ft == 1:
                pred = a
            elif ft == 2:
                pred = b
            elif ft == 3:
                pred = (a + b) // 2
            else:
                p = a + b - cc
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - cc)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else cc)
            out.append((line[x] - pred) % 256)
        prev = line

    def chunk(k, body):
        return struct.pack(">I", len(body)) + k + body + struct.pack(">I", zlib.crc32(k + body))

    ihdr = struct.pack(">IIBBBBB", w, h, 16, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(out))) + chunk(b"IEND", b"")


def test_png_16bit_every_filter(tmp_path):
    c = np.random.default_rng(2).integers(0, 65536, (10, 5, 4)).astype(np.uint16)
    f = tmp_path / "f.png"
    f.write_bytes(_paeth_png(c))
    np.testing.assert_array_equal(io.png.png_codes(f)[0], c)
    np.testing.assert_array_equal(io.read_image(f), (c / 65535.0).astype(np.float32))


def test_png_errors(tmp_path):
    f = tmp_path / "bad.png"
    for blob in [b"GIF89a", b"\x89PNG\r\n\x1a\n" + b"\0" * 10,
                 _paeth_png(np.zeros((3, 3, 4), np.uint16))[:60]]:
        f.write_bytes(blob)
        with pytest.raises(retrogpu.ImageFileError, match="bad.png"):
            io.read_image(f)
    with pytest.raises(retrogpu.ImageFileError):
        io.write_image(tmp_path / "o.png", np.full((2, 2), 300), bits=8)
