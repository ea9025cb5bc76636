"""Radiance RGBE: the published conversion facts, both scanline encodings, orientations, errors.

Expected values: hdr-techniques §7 (Radiance setcolr/colr_color: 1.0 -> (128,128,128,129),
<= 1e-32 and negatives -> 0, 0.39 % bound with the +0.5 decode), and bytes assembled by hand from
the file-format description in this test.
"""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, strategies as st

import retrogpu
from retrogpu import io
from retrogpu.io import float_to_rgbe, rgbe_to_float


def test_one_encodes_as_128_128_128_129():
    np.testing.assert_array_equal(float_to_rgbe([1.0, 1.0, 1.0]), [128, 128, 128, 129])
    assert rgbe_to_float(np.array([128, 128, 128, 129])).tolist() == [1.00390625] * 3
    assert rgbe_to_float(np.array([128, 128, 128, 129]), offset=0.0).tolist() == [1.0] * 3


def test_tiny_and_negative_go_to_zero():
    np.testing.assert_array_equal(float_to_rgbe([1e-32, 1e-33, 0.0]), [0, 0, 0, 0])
    np.testing.assert_array_equal(float_to_rgbe([-1.0, -5.0, -0.0]), [0, 0, 0, 0])
    np.testing.assert_array_equal(float_to_rgbe([-1.0, 0.5, 0.25]), [0, 128, 64, 128])
    assert float_to_rgbe([1.0000001e-32, 0, 0])[3] != 0
    np.testing.assert_array_equal(rgbe_to_float(np.array([200, 10, 10, 0])), [0, 0, 0])


def test_overflow_saturates_instead_of_wrapping():
    out = float_to_rgbe([2.0 ** 128, 1.0, np.inf])
    assert out[3] == 255 and out[0] == 255 and out[2] == 255


def ref_setcolr(r, g, b):
    """Radiance setcolr with exact rational arithmetic."""
    d = max(r, g, b)
    if d <= 1e-32:
        return [0, 0, 0, 0]
    m, e = math.frexp(d)
    scale = Fraction(m) * 256 / Fraction(d)
    return [int(Fraction(c) * scale) if c > 0 else 0 for c in (r, g, b)] + [e + 128]


pos = st.floats(0, 1e30, allow_subnormal=False) | st.sampled_from([0.5, 1.0, 0.999999, 255.99, 1e-32, 2e-32, 3.0])


@given(st.lists(st.tuples(pos, pos, pos), min_size=1, max_size=30))
def test_encode_matches_exact_setcolr_and_error_bound(px):
    a = np.array(px, dtype=np.float64)
    got = float_to_rgbe(a)
    want = np.array([ref_setcolr(*p) for p in px])
    np.testing.assert_array_equal(got, want)
    back = rgbe_to_float(got).astype(np.float64)
    d = a.max(axis=1)
    ok = d > 1e-32
    idx = a.argmax(axis=1)
    rel = np.abs(back[np.arange(len(a)), idx] - d) / np.where(ok, d, 1)
    assert np.all(rel[ok] <= 0.5 / 128 + 1e-15)  # 0.39 % with Radiance's +0.5 decode


def _header(res=b"-Y 2 +X 9"):
    return b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\nEXPOSURE=1.5\n\n" + res + b"\n"


def _pixels(h, w, seed=0):
    rng = np.random.default_rng(seed)
    rgbe = rng.integers(128, 256, (h, w, 4)).astype(np.uint8)
    rgbe[..., 3] = rng.integers(120, 140, (h, w))
    rgbe[0, 2:7] = rgbe[0, 2]  # a run
    return rgbe


def test_new_rle_scanlines_hand_assembled(tmp_path):
    rgbe = _pixels(2, 9)
    body = b""
    for row in rgbe:
        body += bytes([2, 2, 0, 9])
        for p in range(4):
            plane = row[:, p].tobytes()
            if plane[2:7] == bytes([plane[2]]) * 5:  # literal 2, run 5, literal 2
                body += bytes([2]) + plane[:2] + bytes([128 + 5, plane[2]]) + bytes([2]) + plane[7:]
            else:
                body += bytes([9]) + plane
    f = tmp_path / "rle.hdr"
    f.write_bytes(_header() + body)
    img = io.read_hdr(f)
    np.testing.assert_array_equal(img.rgbe, rgbe)
    assert img.exposure == 3.0 and img.format == "32-bit_rle_rgbe"
    np.testing.assert_array_equal(io.read_image(f), rgbe_to_float(rgbe))


def test_flat_and_old_rle_scanlines(tmp_path):
    rgbe = _pixels(2, 9, seed=1)
    f = tmp_path / "flat.hdr"
    f.write_bytes(_header() + rgbe.tobytes())  # flat (first byte != 2)
    np.testing.assert_array_equal(io.read_hdr(f).rgbe, rgbe)
    # old RLE: pixel, then (1,1,1,n) repeats it n times; consecutive runs shift by 8
    p = bytes([200, 150, 100, 130])
    body = p + bytes([1, 1, 1, 3]) + bytes([10, 20, 200, 129]) * 5  # row 0: 4 x p, 5 others
    body += p + bytes([1, 1, 1, 8])  # row 1: 9 x p
    f2 = tmp_path / "old.hdr"
    f2.write_bytes(_header() + body)
    got = io.read_hdr(f2).rgbe
    assert (got[0, :4] == list(p)).all() and (got[0, 4:] == [10, 20, 200, 129]).all()
    assert (got[1] == list(p)).all()
    # run counts shift: (1,1,1,1),(1,1,1,1) = 1 + 256 copies
    w = 300
    f3 = tmp_path / "shift.hdr"
    f3.write_bytes(b"#?RADIANCE\n\n-Y 1 +X 300\n" + p + bytes([1, 1, 1, 1, 1, 1, 1, 1]) + p * (w - 258))
    assert (io.read_hdr(f3).rgbe[0] == list(p)).all()


ORIENTS = ["-Y 3 +X 4", "-Y 3 -X 4", "+Y 3 +X 4", "+Y 3 -X 4",
           "+X 4 +Y 3", "+X 4 -Y 3", "-X 4 +Y 3", "-X 4 -Y 3"]


def standard_from_stream(stream, res):
    """Place file-order pixels into a top-to-bottom, left-to-right image (Radiance: +Y is up)."""
    (s1, n1), (s2, n2) = [(tok[:2], int(num)) for tok, num in zip(res.split()[0::2], res.split()[1::2])]
    axes = {s1[1]: (s1[0], n1), s2[1]: (s2[0], n2)}
    h, w = axes["Y"][1], axes["X"][1]
    out = np.zeros((h, w) + stream.shape[1:], stream.dtype)
    for k, px in enumerate(stream):
        slow, fast = divmod(k, n2)
        coord = {}
        for (tok, n), i in (((s1, n1), slow), ((s2, n2), fast)):
            coord[tok[1]] = i if tok[0] == "+" else n - 1 - i
        out[h - 1 - coord["Y"], coord["X"]] = px
    return out


@pytest.mark.parametrize("res", ORIENTS)
def test_all_eight_orientations(tmp_path, res):
    stream = _pixels(1, 12, seed=3)[0]
    f = tmp_path / "o.hdr"
    f.write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + res.encode() + b"\n" + stream.tobytes())
    got = io.read_hdr(f)
    np.testing.assert_array_equal(got.rgbe, standard_from_stream(stream, res))
    assert got.rgbe.shape == (3, 4, 4)


@given(st.integers(1, 40), st.integers(1, 3), st.integers(0, 2 ** 16), st.booleans())
def test_write_read_round_trip(w, h, seed, rle):
    import tempfile
    from pathlib import Path

    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 4, (h, w, 3)) ** 3
    a[:, : w // 2] = a[:, :1]  # runs
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "x.hdr"
        io.write_image(p, a, rle=rle, exposure=0.5)
        img = io.read_hdr(p)
    np.testing.assert_array_equal(img.rgbe, float_to_rgbe(a))
    assert img.exposure == 0.5


def test_errors_name_the_file(tmp_path):
    f = tmp_path / "bad.hdr"
    cases = {
        b"P6\n": "not a Radiance file",
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n": "blank line",
        b"#?RADIANCE\nFORMAT=24-bit\n\n-Y 1 +X 1\n\0\0\0\0": "unsupported FORMAT",
        b"#?RADIANCE\nEXPOSURE=abc\n\n-Y 1 +X 1\n\0\0\0\0": "EXPOSURE",
        b"#?RADIANCE\n\n-Y 1 -Y 1\n\0\0\0\0": "resolution",
        b"#?RADIANCE\n\n-Y 2 +X 2\n\0\0\0\0": "truncated",
        b"#?RADIANCE\n\n-Y 100000 +X 100000\n\0\0\0\0": "cannot fit",
        b"#?RADIANCE\n\n-Y 1 +X 8\n\x02\x02\x00\x09": "width 9",
        b"#?RADIANCE\n\n-Y 1 +X 8\n\x02\x02\x00\x08\x90\x01": "overruns",
        b"#?RADIANCE\n\n-Y 1 +X 4\n\x01\x01\x01\x02": "no pixel before",
    }
    for blob, words in cases.items():
        f.write_bytes(blob)
        with pytest.raises(retrogpu.ImageFileError) as exc:
            io.read_image(f)
        assert str(f) in str(exc.value) and words in str(exc.value), (blob, str(exc.value))


def test_write_is_atomic_and_does_not_overwrite(tmp_path):
    f = tmp_path / "a.hdr"
    io.write_image(f, np.ones((2, 2, 3)))
    with pytest.raises(retrogpu.ImageFileError, match="exists"):
        io.write_image(f, np.zeros((2, 2, 3)))
    assert io.read_image(f)[0, 0, 0] > 1
    io.write_image(f, np.zeros((2, 2, 3)), overwrite=True)
    assert io.read_image(f).max() == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.hdr"]  # no temporary left behind
    with pytest.raises(retrogpu.ImageFileError):
        io.write_image(tmp_path / "nope" / "a.hdr", np.zeros((2, 2, 3)))
    with pytest.raises(retrogpu.ImageFileError):
        io.write_image(tmp_path / "b.hdr", np.zeros((2, 2, 5)))
    with pytest.raises(retrogpu.ImageFileError, match="extension"):
        io.write_image(tmp_path / "b.tiff", np.zeros((2, 2, 3)))


def test_non_numeric_arrays_are_refused_by_every_writer(tmp_path):
    for ext in (".hdr", ".pfm", ".exr", ".png"):
        with pytest.raises(retrogpu.ImageFileError, match=ext.strip(".")):
            io.write_image(tmp_path / f"s{ext}", np.array([["a", "b"]]))
    assert list(tmp_path.iterdir()) == []
