"""The specialised loops of `retrogpu.texture.fast` give exactly the bits of the numpy reference.

`sample_tile` / `sample_packed` dispatch (``fast._plan``) 2D one-level point and bilinear sampling
with clamp/clamp or wrap/wrap addressing to loops of their own. Each test below names the loop
it expects the dispatch to take, then compares every output bit with `retrogpu.texture.sample`
(the numpy reference) on coordinates seeded with the places where addressing and filtering
change: texel edges and centres (exact half-texel ties for bilinear), one ulp either side, weight
quantization ties and carries, 0, -0.0, 1, negatives, values beyond COORD_LIMIT texels, NaN, ±inf.
"""

import math

import numpy as np
from hypothesis import given, strategies as st

from retrogpu.formats.texel import COORD_LIMIT
from retrogpu.texture import SamplerState, Texture, fast, sample

# (filter, address, weight_bits given) -> the loop `_plan` must pick
SPECIALISED = {
    ("point", "clamp", False): fast.PLAN_POINT_CC,
    ("point", "wrap", False): fast.PLAN_POINT_WW,
    ("linear", "clamp", False): fast.PLAN_LINEAR_CC,
    ("linear", "wrap", False): fast.PLAN_LINEAR_WW,
    ("linear", "clamp", True): fast.PLAN_LINEAR_CC_Q,
    ("linear", "wrap", True): fast.PLAN_LINEAR_WW_Q,
}
# point ignores the weight bits
SPECIALISED.update({("point", a, True): SPECIALISED[("point", a, False)] for a in ("clamp", "wrap")})

SPECIAL = [None, float("nan"), float("inf"), -float("inf"), 0.0, -0.0, 1.0, -1.0, 1e30, -1e30, 1e-300]


def coords_for(size, wbits):
    """Normalized coordinates along an axis of ``size`` texels, seeded with every boundary."""
    k = st.integers(-2 * size - 2, 2 * size + 2)
    edges = k.map(lambda i: i / size)
    centres = k.map(lambda i: (i + 0.5) / size)  # bilinear: exact tie between two texels
    nudged = st.tuples(st.one_of(edges, centres), st.sampled_from([-1, 1])).map(
        lambda p: math.nextafter(p[0], p[1] * math.inf))
    beyond = st.sampled_from([1, -1]).flatmap(  # past +-COORD_LIMIT texels, and right at it
        lambda sg: st.sampled_from([sg * COORD_LIMIT / size, sg * (COORD_LIMIT + 1) / size,
                                    sg * 2 * COORD_LIMIT / size, sg * (COORD_LIMIT - 0.5) / size]))
    parts = [edges, centres, nudged, beyond, st.floats(-3.5, 3.5),
             st.sampled_from(SPECIAL[1:])]
    if wbits is not None:
        q = 2 ** wbits
        # texel-space fraction (j + 0.5) / 2^wbits: a rounding tie of the weight quantization;
        # j = q - 1 rounds up to 1 (the carry into the next texel)
        ties = st.tuples(k, st.integers(0, q - 1)).map(lambda p: (p[0] + 0.5 + (p[1] + 0.5) / q) / size)
        parts.append(ties)
    return st.one_of(*parts)


@st.composite
def case(draw, filt, addr, quantized, mips):
    w = draw(st.sampled_from([2, 3, 4, 5, 7, 8] if mips else [1, 2, 3, 4, 5, 7, 8]))
    h = draw(st.sampled_from([2, 3, 5, 8] if mips else [1, 2, 3, 5, 8]))
    seed = draw(st.integers(0, 2 ** 16))
    rng = np.random.default_rng(seed)
    img = rng.uniform(-2, 2, (h, w, 4))
    # Quirk: infinite texels check the "weight 0 returns p exactly" rule (p + 0 * (inf - p) is NaN)
    img[rng.uniform(size=(h, w, 4)) < 0.1] = np.inf
    img[rng.uniform(size=(h, w, 4)) < 0.05] = -np.inf
    levels = False
    if mips:  # the full chain down to 1x1, any sizes
        top = max(w, h).bit_length() - 1
        levels = [rng.uniform(-1, 1, (max(h >> k, 1), max(w >> k, 1), 4)) for k in range(1, top + 1)]
    tex = Texture.from_array(img, format="A32B32G32R32F", mips=levels)
    wbits = draw(st.sampled_from([0, 1, 3, 6])) if quantized else None
    smp = SamplerState(filter=filt, address_u=addr[0], address_v=addr[1], mip="none",
                       weight_bits=wbits, weight_rounding=draw(st.sampled_from(["nearest", "truncate"])),
                       lod_bias=draw(st.sampled_from([0.0, 1.5, -2.0])), border=(0.5, -0.25, 2.0, 1.0))
    n = draw(st.integers(1, 40))
    pts = draw(st.lists(st.tuples(coords_for(w, wbits), coords_for(h, wbits)), min_size=n, max_size=n))
    lods = draw(st.lists(st.sampled_from([0.0, 0.5, 1.0, 2.5, -1.0, 7.0, float("nan"), float("inf")]),
                         min_size=n, max_size=n))
    return tex, smp, np.array(pts, dtype=np.float64), np.array(lods, dtype=np.float64)


def check(tex, smp, coords, lod, expected_plan):
    data, meta = tex.packed()
    row = smp.row()
    assert fast._plan(meta, fast._state(meta, row)) == expected_plan
    want = sample(tex, smp, coords, lod)
    m = coords.shape[0]
    # sample_tile, the executor's entry: PC a (4, M) block (rows 2, 3 junk), one spare column
    pc = np.full((4, m + 1), np.nan)
    pc[:2, :m] = coords.T
    pc[2, :m] = 0.75
    res = np.full((4, m + 1), np.nan)
    fast.sample_tile(data, meta, row, pc, lod, res, m)
    np.testing.assert_array_equal(res[:, :m].T.view(np.uint64), want.view(np.uint64))
    assert np.isnan(res[:, m]).all()  # nothing written past m
    # the coordinate block as the destination (texld r0, r0 in the executor)
    same = pc.copy()
    fast.sample_tile(data, meta, row, same, lod, same, m)
    np.testing.assert_array_equal(same[:, :m].T.view(np.uint64), want.view(np.uint64))
    # sample_packed with (N, 2) and (N, 3) coordinates (transposed, strided views inside)
    for k in (2, 3):
        c = np.ascontiguousarray(np.concatenate([coords, np.full((m, 1), 0.5)], axis=1)[:, :k])
        out = np.empty((m, 4))
        fast.sample_packed(data, meta, row, c, lod, out)
        np.testing.assert_array_equal(out.view(np.uint64), want.view(np.uint64))


@given(st.data(), st.sampled_from(["point", "linear"]), st.sampled_from(["clamp", "wrap"]), st.booleans(),
       st.booleans())
def test_specialised_loops_match_reference_bit_for_bit(data, filt, addr, quantized, mips):
    tex, smp, coords, lod = data.draw(case(filt, (addr, addr), quantized, mips))
    check(tex, smp, coords, lod, SPECIALISED[(filt, addr, quantized)])


@given(st.data(), st.sampled_from(["point", "linear"]), st.booleans(),
       st.sampled_from([("mirror", "mirror"), ("clamp", "wrap"), ("wrap", "clamp"), ("border", "border"),
                        ("mirroronce", "clamp")]))
def test_unspecialised_address_modes_fall_back_with_same_bits(data, filt, quantized, addr):
    tex, smp, coords, lod = data.draw(case(filt, addr, quantized, False))
    check(tex, smp, coords, lod, fast.PLAN_GENERIC)


@given(st.data(), st.sampled_from(["point", "linear"]), st.sampled_from(["point", "linear"]))
def test_mipmapped_sampling_falls_back_and_one_level_stays_specialised(data, filt, mip):
    tex, smp, coords, lod = data.draw(case(filt, ("clamp", "clamp"), False, True))
    assert tex.num_levels > 1
    smp = SamplerState(filter=filt, mip=mip, address_u="clamp", address_v="clamp")
    check(tex, smp, coords, lod, fast.PLAN_GENERIC)  # several levels, lod decides
    # one level: `mip` cannot matter, level 0 is read for every lod
    one = Texture.from_array(np.asarray(tex.levels[0], dtype=np.float64)[..., :4], format="A32B32G32R32F")
    check(one, smp, coords, lod, SPECIALISED[(filt, "clamp", False)])


def test_cube_rect_and_hemisphere_fall_back():
    rng = np.random.default_rng(5)
    smp = SamplerState(filter="point", address_u="clamp", address_v="clamp")
    cube = Texture.from_array(rng.uniform(0, 1, (6, 4, 4, 4)), format="A32B32G32R32F", kind="cube")
    rect = Texture.from_array(rng.uniform(0, 1, (3, 5, 4)), format="A32B32G32R32F", kind="rect")
    hemi = Texture.from_array(rng.uniform(-1, 1, (4, 4, 2)), format="V16U16", hilo_third="hemisphere")
    for tex in (cube, rect, hemi):
        data, meta = tex.packed()
        assert fast._plan(meta, fast._state(meta, smp.row())) == fast.PLAN_GENERIC


@given(st.data(), st.sampled_from(["point", "linear"]), st.sampled_from(["clamp", "wrap", "mirror"]),
       st.booleans(), st.integers(0, 8))
def test_result_rows_overlapping_the_coordinate_rows(data, filt, addr, quantized, rb):
    # The executor passes PC = R[cb:cb + 4] and res = R[rb:rb + 4] of one (rows, tile) array, and
    # the blocks may share rows (TEXLD in place): column q of res depends on column q of PC only.
    tex, smp, coords, lod = data.draw(case(filt, (addr, addr), quantized, False))
    data_, meta = tex.packed()
    want = sample(tex, smp, coords, lod)
    m = coords.shape[0]
    rows = np.full((12, m + 3), np.nan)
    cb = 4
    rows[cb:cb + 2, :m] = coords.T
    fast.sample_tile(data_, meta, smp.row(), rows[cb:cb + 4], lod, rows[rb:rb + 4], m)
    np.testing.assert_array_equal(rows[rb:rb + 4, :m].T.view(np.uint64), want.view(np.uint64))
    assert np.isnan(rows[:, m:]).all()
