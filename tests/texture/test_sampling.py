"""Point and bilinear sampling against an independent float64 implementation of the formulas.

The reference below is written from pipeline-semantics §5.1-5.3 (OpenGL 1.2 §3.8.8, D3D9
texture addressing / bilinear filtering pages): texel centres at (i + 0.5)/W, point i = floor(sW),
bilinear as the *weighted sum* (1-a)(1-b)T00 + a(1-b)T10 + (1-a)bT01 + abT11, address modes on
integer indices, mip levels by round-to-nearest (point) or a blend of the two nearest (linear).
"""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

import retrogpu
from retrogpu.texture import SamplerState, Texture, fast, lod_from_derivatives, project, quad_derivatives, sample

MODES = ["wrap", "mirror", "clamp", "border", "mirroronce"]


def ref_index(i, n, mode):
    """(index or None for border)."""
    if mode == "wrap":
        return i % n
    if mode == "mirror":
        m = i % (2 * n)
        return m if m < n else 2 * n - 1 - m
    if mode == "clamp":
        return min(max(i, 0), n - 1)
    if mode == "border":
        return i if 0 <= i < n else None
    j = i if i >= 0 else -i - 1  # mirror once about 0 ...
    return min(j, n - 1)  # ... then clamp


def ref_tap(img, i, j, smp):
    h, w = img.shape[:2]
    ii = ref_index(i, w, smp.address_u)
    jj = ref_index(j, h, smp.address_v)
    if ii is None or jj is None:
        return np.array(smp.border)
    return img[jj, ii].astype(np.float64)


def ref_level(img, s, t, smp):
    h, w = img.shape[:2]
    if smp.filter == "point":
        return ref_tap(img, math.floor(s * w), math.floor(t * h), smp)
    x, y = s * w - 0.5, t * h - 0.5
    if smp.weight_bits is not None:  # quantize the texel-space coordinate to k fraction bits
        k = 2.0 ** smp.weight_bits
        r = 0.5 if smp.weight_rounding == "nearest" else 0.0
        x, y = math.floor(x * k + r) / k, math.floor(y * k + r) / k
    i0, j0 = math.floor(x), math.floor(y)
    a, b = x - i0, y - j0
    return ((1 - a) * (1 - b) * ref_tap(img, i0, j0, smp) + a * (1 - b) * ref_tap(img, i0 + 1, j0, smp)
            + (1 - a) * b * ref_tap(img, i0, j0 + 1, smp) + a * b * ref_tap(img, i0 + 1, j0 + 1, smp))


def ref_sample(levels, s, t, smp, lod=0.0):
    lam = lod + smp.lod_bias
    n = len(levels)
    if smp.mip == "none" or n == 1:
        return ref_level(levels[0], s, t, smp)
    if smp.mip == "point":
        return ref_level(levels[min(max(math.floor(lam + 0.5), 0), n - 1)], s, t, smp)
    lam = min(max(lam, 0.0), n - 1.0)
    l0 = math.floor(lam)
    f = lam - l0
    s0 = ref_level(levels[l0], s, t, smp)
    return s0 if f == 0 else (1 - f) * s0 + f * ref_level(levels[min(l0 + 1, n - 1)], s, t, smp)


def coord_strategy(size):
    """Normalized coordinates seeded with every edge: texel boundaries, centres, +-1 ulp, far."""
    k = st.integers(-2 * size - 1, 2 * size + 1)
    edges = k.map(lambda i: i / size)
    centres = k.map(lambda i: (i + 0.5) / size)
    nudged = st.tuples(edges, st.sampled_from([-1, 1])).map(lambda p: math.nextafter(p[0], p[1] * math.inf))
    return st.one_of(edges, centres, nudged, st.floats(-3.5, 3.5), st.sampled_from([0.0, -0.0, 1.0, 1e-300]))


samplers = st.builds(
    SamplerState,
    filter=st.sampled_from(["point", "linear"]),
    address_u=st.sampled_from(MODES), address_v=st.sampled_from(MODES),
    border=st.tuples(*[st.sampled_from([0.0, 1.0, -0.5, 0.25])] * 4),
    weight_bits=st.sampled_from([None, None, 0, 1, 4, 6, 8]),
    weight_rounding=st.sampled_from(["nearest", "truncate"]))


@st.composite
def texture_case(draw):
    w = draw(st.integers(1, 5))
    h = draw(st.integers(1, 5))
    seed = draw(st.integers(0, 2 ** 16))
    img = np.random.default_rng(seed).uniform(-2, 2, (h, w, 4)).astype(np.float32)
    return img, w, h


@given(texture_case(), samplers, st.data())
def test_2d_sampling_matches_reference(case, smp, data):
    img, w, h = case
    tex = Texture.from_array(img, format="A32B32G32R32F")
    cs = data.draw(st.lists(st.tuples(coord_strategy(w), coord_strategy(h)), min_size=1, max_size=12))
    coords = np.array(cs, dtype=np.float64)
    got = sample(tex, smp, coords)
    want = np.array([ref_sample([img], s, t, smp) for s, t in cs])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("filt", ["point", "linear"])
def test_every_address_mode_at_every_edge(mode, filt):
    # A 3x2 texture of 8-bit codes; the reference reads codes/255 exactly.
    codes = np.array([[[0, 10, 20, 255], [30, 40, 50, 128], [60, 70, 80, 0]],
                      [[90, 100, 110, 1], [120, 130, 140, 2], [150, 160, 170, 3]]], dtype=np.uint8)
    tex = Texture.from_texels(codes, format="A8R8G8B8")
    img = codes.astype(np.float64) / 255
    smp = SamplerState(filter=filt, address_u=mode, address_v=mode, border=(0.5, 0.25, 0.125, 1.0))
    w, h = 3, 2
    ss = sorted({i / w + d for i in range(-7, 11) for d in (-1e-9, 0, 1e-9, 0.5 / w)})
    ts = sorted({j / h + d for j in range(-5, 8) for d in (-1e-9, 0, 1e-9, 0.5 / h)})
    coords = np.array([(s, t) for s in ss for t in ts])
    got = sample(tex, smp, coords)
    want = np.array([ref_sample([img], s, t, smp) for s, t in coords])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_texel_centres_are_exact_and_constant_channels_stay_exact():
    codes = np.arange(16, dtype=np.uint8).reshape(4, 4, 1) * 16
    tex = Texture.from_texels(codes, format="L8")
    smp = SamplerState(filter="linear", address_u="clamp", address_v="clamp")
    i, j = np.meshgrid(np.arange(4), np.arange(4))
    coords = np.stack([(i.ravel() + 0.5) / 4, (j.ravel() + 0.5) / 4], axis=1)
    got = sample(tex, smp, coords)
    np.testing.assert_array_equal(got[:, 0], codes[j.ravel(), i.ravel(), 0] / 255)
    # D3D9 bilinear doc: 4x4 texture, (0.375, 0.375) is texel (1,1)'s centre
    np.testing.assert_array_equal(sample(tex, smp, [[0.375, 0.375]])[0, 0], codes[1, 1, 0] / 255)
    rng = np.random.default_rng(3)
    anywhere = sample(tex, smp, rng.uniform(-2, 3, (200, 2)))
    assert np.all(anywhere[:, 3] == 1.0)  # alpha default exactly 1 after filtering


@given(st.integers(0, 2 ** 16), st.sampled_from(["none", "point", "linear"]),
       st.sampled_from(["point", "linear"]), st.floats(-2, 2),
       st.lists(st.floats(-1.5, 5.5) | st.sampled_from([0.0, 0.5, 1.0, 1.5, 2.5, -0.5, 100.0]),
                min_size=1, max_size=10))
def test_mip_selection_matches_reference(seed, mip, filt, bias, lods):
    rng = np.random.default_rng(seed)
    lv = [rng.uniform(0, 1, (8 >> k, 8 >> k, 4)).astype(np.float32) for k in range(4)]
    tex = Texture.from_array(lv[0], format="A32B32G32R32F", mips=lv[1:])
    smp = SamplerState(filter=filt, mip=mip, lod_bias=bias, address_u="wrap", address_v="mirror")
    coords = rng.uniform(-1, 2, (len(lods), 2))
    got = sample(tex, smp, coords, np.array(lods))
    want = np.array([ref_sample(lv, s, t, smp, l) for (s, t), l in zip(coords, lods)])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_hemisphere_is_formed_after_filtering():
    codes = np.array([[[32767, 0], [0, 0]]], dtype=np.int16)  # hi: 32767/32768 then 0
    tex = Texture.from_texels(codes, format="SIGNED_HILO16", hilo_third="hemisphere")
    smp = SamplerState(filter="linear", address_u="clamp", address_v="clamp")
    r = sample(tex, smp, [[0.5, 0.5]])[0]  # halfway between the two texels
    hi = 0.5 * 32767 / 32768
    assert r[0] == hi and r[1] == 0.0
    assert r[2] == math.sqrt(1 - hi * hi)  # not the mean of the two texels' hemispheres
    d3d9 = sample(tex.with_decode(hilo_third="d3d9"), smp, [[0.5, 0.5]])[0]
    assert d3d9[2] == 1.0 and d3d9[3] == 1.0


def test_projective_divide_and_lod_helpers():
    np.testing.assert_array_equal(project([[2.0, 4.0, 2.0]]), [[1.0, 2.0]])
    np.testing.assert_array_equal(project([[1.0, 1.0, 1.0, 4.0]]), [[0.25, 0.25, 0.25]])
    assert lod_from_derivatives([1 / 64, 0], [0, 1 / 64], (64, 64)) == 0.0
    assert lod_from_derivatives([2 / 64, 0], [0, 1 / 64], (64, 32)) == 1.0
    assert lod_from_derivatives([0, 0], [0, 4 / 32], (64, 32)) == 2.0
    assert lod_from_derivatives([0, 0], [0, 0], (8, 8)) == -np.inf
    # a linear ramp s = 0.1 x + 0.02 y on a 5x3 image: every quad, odd edges included, sees the slope
    y, x = np.mgrid[0:3, 0:5].astype(np.float64)
    st_ = np.stack([0.1 * x + 0.02 * y, 0.3 * y], axis=-1)
    dx, dy = quad_derivatives(st_)
    np.testing.assert_allclose(dx, np.broadcast_to([0.1, 0.0], dx.shape), atol=1e-15)
    np.testing.assert_allclose(dy, np.broadcast_to([0.02, 0.3], dy.shape), atol=1e-15)


def test_sample_rejects_bad_arguments():
    tex = Texture.from_array(np.zeros((2, 2, 4)), format="A8R8G8B8")
    with pytest.raises(retrogpu.FormatError):
        sample(tex, "linear", [[0, 0]])
    with pytest.raises(retrogpu.FormatError):
        sample(tex, SamplerState(), [[0.0]])
    with pytest.raises(retrogpu.FormatError):
        SamplerState(filter="cubic")
    with pytest.raises(retrogpu.FormatError):
        SamplerState(address_u="repeat")
    with pytest.raises(retrogpu.FormatError):
        SamplerState(border=(1, 2))
    assert hash(SamplerState(filter="LINEAR")) == hash(SamplerState(filter="linear"))


# ------------------------------------------------------------------ numba == numpy, bit for bit

wild = st.one_of(st.floats(-4, 4), st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e30,
                                                      -1e30, 0.0, -0.0, 0.5, 1.0]))


@given(st.integers(0, 2 ** 16), st.sampled_from(["2d", "cube"]), st.integers(1, 4), samplers,
       st.sampled_from(["none", "point", "linear"]), st.sampled_from(["d3d9", "hemisphere"]),
       st.lists(st.tuples(wild, wild, wild, wild), min_size=1, max_size=30))
def test_numba_sample_packed_equals_numpy_bit_for_bit(seed, kind, size, smp, mip, third, rows):
    rng = np.random.default_rng(seed)
    n = 2 ** size
    shape = (n, n, 2) if kind == "2d" else (6, n, n, 2)
    tex = Texture.from_array(rng.uniform(-1, 1, shape), format="V16U16", kind=kind, mips=True,
                             hilo_third=third)
    smp = SamplerState(filter=smp.filter, mip=mip, address_u=smp.address_u, address_v=smp.address_v,
                       border=smp.border, weight_bits=smp.weight_bits, lod_bias=0.25,
                       weight_rounding=smp.weight_rounding)
    arr = np.array(rows, dtype=np.float64)
    coords, lod = np.ascontiguousarray(arr[:, :3]), np.ascontiguousarray(arr[:, 3])
    want = sample(tex, smp, coords, lod)
    data, meta = tex.packed()
    got = np.empty_like(want)
    fast.sample_packed(data, meta, smp.row(), coords, lod, got)
    np.testing.assert_array_equal(got.view(np.uint64), want.view(np.uint64))
    # the executor's entry points, on slices of concatenated arrays as `_fast_kernel` passes them
    tdata = np.concatenate([np.full(8, np.nan), data])[8:]
    tmeta = np.concatenate([np.zeros(7, dtype=np.int64), meta])[7:]
    row = np.stack([smp.row(), smp.row()])[1]
    one = np.empty_like(want)
    o4 = np.zeros(4)
    for p in range(len(rows)):
        fast.sample_one(tdata, tmeta, row, coords[p, 0], coords[p, 1], coords[p, 2], lod[p], o4)
        one[p] = o4
    np.testing.assert_array_equal(one.view(np.uint64), want.view(np.uint64))
    for p in range(len(rows)):
        one[p] = fast.sample4(tdata, tmeta, row, coords[p, 0], coords[p, 1], coords[p, 2], lod[p])
    np.testing.assert_array_equal(one.view(np.uint64), want.view(np.uint64))
    pc = np.concatenate([coords.T, np.full((1, len(rows)), np.nan)])  # (4, M) like the tile's PC
    res = np.full((4, len(rows) + 1), np.nan)
    fast.sample_tile(tdata, tmeta, row, pc, lod, res, len(rows))
    np.testing.assert_array_equal(res[:, :-1].T.view(np.uint64), want.view(np.uint64))
    assert np.isnan(res[:, -1]).all()  # nothing written past m
    if kind == "2d":  # (N, 2) coordinates
        got2 = np.empty_like(want)
        fast.sample_packed(data, meta, smp.row(), np.ascontiguousarray(coords[:, :2]), lod, got2)
        np.testing.assert_array_equal(got2.view(np.uint64), want.view(np.uint64))


def test_weight_bits_round_or_truncate():
    tex = Texture.from_texels(np.array([[[0], [255]]], dtype=np.uint8), format="L8")
    # s·W − 0.5 = 0.8 -> alpha 0.8 between the two texels
    s = (0.8 + 0.5) / 2
    exact = SamplerState(filter="linear", address_u="clamp", address_v="clamp")
    assert abs(sample(tex, exact, [[s, 0.5]])[0, 0] - 0.8) < 1e-15
    near = SamplerState(filter="linear", address_u="clamp", address_v="clamp", weight_bits=2)
    trunc = SamplerState(filter="linear", address_u="clamp", address_v="clamp", weight_bits=2,
                         weight_rounding="truncate")
    assert sample(tex, near, [[s, 0.5]])[0, 0] == 0.75  # 0.8 -> 3/4
    assert sample(tex, trunc, [[s, 0.5]])[0, 0] == 0.75
    s = (0.9 + 0.5) / 2
    assert sample(tex, near, [[s, 0.5]])[0, 0] == 1.0  # 0.9 -> 4/4: carries into the next texel
    assert sample(tex, trunc, [[s, 0.5]])[0, 0] == 0.75
    with pytest.raises(retrogpu.FormatError):
        SamplerState(weight_rounding="up")
