"""Rectangle textures (NV_texture_rectangle, ``kind="rect"``): texel-unit coordinates.

Independent reference written from NV_texture_rectangle / pipeline-semantics §2.2: the 2D
formulas with u = s, v = t (no multiplication by the size): point i = floor(u); bilinear
i0 = floor(u - 0.5), a = frac(u - 0.5), result the weighted sum of the four taps; addressing
clamp or border only; no mip levels.
"""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

import retrogpu
from retrogpu.texture import SamplerState, Texture, fast, sample

W, H = 5, 3     # non-power-of-two: what rectangle textures exist for


def image(w=W, h=H):
    # exact 8-bit codes: texel (row j, column i) = ((w j + i)/255, j/255, i/255, 1)
    j, i = np.mgrid[0:h, 0:w]
    return np.stack([(w * j + i) / 255.0, j / 255.0, i / 255.0, np.ones((h, w))], axis=-1)


def ref_tap(img, i, j, mode, border):
    h, w = img.shape[:2]
    if mode == "border" and not (0 <= i < w and 0 <= j < h):
        return np.asarray(border, dtype=np.float64)
    return img[min(max(j, 0), h - 1), min(max(i, 0), w - 1)]


def ref_sample(img, filt, mode, border, u, v):
    if filt == "point":
        return ref_tap(img, math.floor(u), math.floor(v), mode, border)
    x, y = u - 0.5, v - 0.5
    i0, j0 = math.floor(x), math.floor(y)
    a, b = x - i0, y - j0
    return ((1 - a) * (1 - b) * ref_tap(img, i0, j0, mode, border)
            + a * (1 - b) * ref_tap(img, i0 + 1, j0, mode, border)
            + (1 - a) * b * ref_tap(img, i0, j0 + 1, mode, border)
            + a * b * ref_tap(img, i0 + 1, j0 + 1, mode, border))


EDGES = [0.0, -0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.5, 4.5, 5.0, 4.999, 3.0, 2.999, -0.5, -1.0, 5.5, 7.25]
COORD = st.one_of(st.sampled_from(EDGES), st.floats(-2.0, 8.0, allow_nan=False))
BORDER = (0.25, 0.5, 0.75, 1.0)


def fast_sample(tex, smp, coords):
    out = np.zeros((len(coords), 4))
    data, meta = tex.packed()
    fast.sample_packed(data, meta, smp.row(), np.ascontiguousarray(coords, dtype=np.float64),
                       np.zeros(len(coords)), out)
    return out


@pytest.mark.parametrize("filt", ["point", "linear"])
@pytest.mark.parametrize("mode", ["clamp", "border"])
@given(u=COORD, v=COORD)
def test_rect_matches_the_texel_unit_formula(filt, mode, u, v):
    img = image()
    tex = Texture.from_array(img, kind="rect")
    smp = SamplerState.make(filter=filt, address=mode, border=BORDER)
    got = sample(tex, smp, [[u, v]])[0]
    want = ref_sample(tex.levels[0], filt, mode, BORDER, u, v)
    if filt == "point":
        assert np.array_equal(got, want)
    else:
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)


@pytest.mark.parametrize("filt", ["point", "linear"])
@pytest.mark.parametrize("mode", ["clamp", "border"])
@pytest.mark.parametrize("wbits", [None, 4])
@given(cs=st.lists(st.tuples(st.one_of(COORD, st.sampled_from([math.nan, math.inf, -math.inf, 1e30])),
                             st.one_of(COORD, st.sampled_from([math.nan, math.inf, -math.inf, -1e30]))),
                   min_size=1, max_size=6))
def test_rect_numba_equals_numpy_bit_for_bit(filt, mode, wbits, cs):
    tex = Texture.from_array(image(), kind="rect")
    smp = SamplerState.make(filter=filt, address=mode, border=BORDER, weight_bits=wbits)
    c = np.array(cs, dtype=np.float64)
    with np.errstate(all="ignore"):
        ref = sample(tex, smp, c)
    assert np.array_equal(ref.view(np.uint64), fast_sample(tex, smp, c).view(np.uint64))


@pytest.mark.parametrize("filt", ["point", "linear"])
def test_rect_at_texel_centres_equals_2d_at_normalized_centres(filt):
    # Power-of-two sizes: (i + 0.5)/w and (j + off)/h are exact, so the 2D path (s*w) and the
    # rectangle path (s) see the same u, and must return the same bits.
    w, h = 8, 4
    img = image(w, h)
    rect = Texture.from_array(img, kind="rect")
    flat = Texture.from_array(img)
    smp = SamplerState.make(filter=filt, address="clamp")
    s = np.array([i + f for i in range(-1, w + 1) for f in (0.0, 0.25, 0.5, 0.75)])
    t = np.resize(np.array([j + f for j in range(-1, h + 1) for f in (0.125, 0.5, 0.875)]), s.size)
    got = sample(rect, smp, np.stack([s, t], axis=1))
    want = sample(flat, smp, np.stack([s / w, t / h], axis=1))
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
    # and the texel centre (i + 0.5, j + 0.5) reads texel (i, j) itself
    centres = np.array([[i + 0.5, j + 0.5] for j in range(h) for i in range(w)])
    assert np.array_equal(sample(rect, smp, centres), rect.levels[0].reshape(-1, 4))


def test_rect_is_2d_data_with_kind_in_meta():
    tex = Texture.from_array(image(), kind="rect")
    assert (tex.width, tex.height, tex.num_levels) == (W, H, 1)
    assert tex.texels.shape == (H, W, 4)
    assert tex.packed()[1][0] == 2
    assert tex.signature[1] == "rect"


def test_rect_rejects_mips_and_wrapping():
    with pytest.raises(retrogpu.FormatError, match="mip"):
        Texture.from_array(np.zeros((4, 4, 4)), kind="rect", mips=[np.zeros((2, 2, 4))])
    with pytest.raises(retrogpu.FormatError):
        Texture.from_array(np.zeros((4, 4, 4)), kind="rect", mips=True)
    tex = Texture.from_array(image(), kind="rect")
    for mode in ("wrap", "mirror", "mirroronce"):
        with pytest.raises(retrogpu.FormatError, match="rectangle"):
            sample(tex, SamplerState.make(address=mode), [[0.5, 0.5]])
    with pytest.raises(retrogpu.FormatError, match="rectangle"):
        sample(tex, SamplerState(address_u="clamp", address_v="wrap"), [[0.5, 0.5]])
