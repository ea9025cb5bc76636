"""dx8_kawase_fake_hdr: the blur's second moments and the whole technique against its ideal.

Expected values are derived, not measured: a pass with taps at ±(k+½) texels is the outer product
of two 1-D kernels with taps ¼ at ±k and ±(k+1), so its per-axis variance is (k² + (k+1)²)/2 and
(0, 1, 2, 2, 3) sums to 0.5 + 2.5 + 6.5 + 6.5 + 12.5 = 28.5 px² (spec hdr-techniques §3, §12.8).

8-bit budget of one pass under nv20 (registers n/255, round to nearest): the four filtered taps
are rounded into t0..t3 (≤ ½ step each, averaged: ≤ ½), the first two add_d2 round (≤ ½ each,
halved by the last: ≤ ¼), the last add_d2 rounds (≤ ½): ≤ 1.25 steps per pass on top of the
input's error (the pass is an average, so input errors do not grow).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import retrogpu as rg
from retrogpu.analysis import filters, metrics
from retrogpu.analysis.registry import load

K = load("dx8_kawase_fake_hdr")

PASS_BUDGET = 1.25   # 8-bit steps per pass, see the module docstring
SEQ = (0, 1, 2, 2, 3)


def _values(tex):
    v = np.asarray(tex.values, dtype=np.float64)
    return v[0] if v.ndim == 4 else v


def _blur(img, ks, profile, fmt):
    h, w = img.shape[:2]
    dev = rg.Device(w, h, precision=profile, format=fmt)
    src = rg.Texture.from_array(img, format=fmt)
    return _values(K.blur_passes(dev, src, ks, target_format=fmt))


def test_sequence_variance_is_28_5_exactly():
    assert sum(Fraction(k * k + (k + 1) ** 2, 2) for k in SEQ) == Fraction(57, 2)
    for k in range(8):
        w = [Fraction(1, 4)] * 4
        _, mean, var = filters.moments(w, [-k - 1, -k, k, k + 1])
        assert mean == 0 and var == Fraction(k * k + (k + 1) ** 2, 2) == Fraction(K.pass_variance(k))


def test_impulse_fp32_refrast_has_variance_28_5():
    img = np.zeros((40, 40, 4))
    img[20, 20] = 1.0
    out = _blur(img, SEQ, "refrast", "A32B32G32R32F")[..., 0]
    for axis in (0, 1):
        s, m, var = filters.image_moments(out, axis)
        # FP32 texture coordinates move the bilinear weights off ½ by ~2^-24 relative.
        assert s == pytest.approx(1.0, abs=1e-5)
        assert m == pytest.approx(20.0, abs=1e-5)
        assert var == pytest.approx(28.5, abs=1e-4)


@pytest.mark.parametrize("k", range(8))
def test_each_pass_variance_fp32(k):
    img = np.zeros((4, 40, 4))
    img[:, 20] = 1.0                       # a vertical line: the x variance of the kernel
    out = _blur(img, (k,), "refrast", "A32B32G32R32F")[..., 0]
    _, _, var = filters.image_moments(out, 1)
    assert var == pytest.approx(K.pass_variance(k), abs=1e-4)


def test_8bit_path_within_budget_and_variance():
    # A 15-texel bar keeps the 8-bit signal far above one step (an impulse fades below ½ step
    # after two passes). Variances add: var(out) = var(bar) + 28.5, var(bar) = (15² − 1)/12.
    w, half = 64, 7
    img = np.zeros((4, w, 4))
    img[:, 32 - half:32 + half + 1] = 1.0
    out = _blur(img, SEQ, "nv20", "A8R8G8B8")[..., 0]
    exact = K.ideal_blur(img[..., :1], SEQ)[..., 0]
    linf = np.abs(out - exact).max() * 255
    assert linf <= PASS_BUDGET * len(SEQ)
    # The variance error follows from the pixel error ε over the support (|x − 32| ≤ 7 + 13):
    # |Δ Σx²m| ≤ ε Σx², |Δ Σm| ≤ ε N, so |Δvar| ≤ ε (Σx² + var·N) / (Σm − εN).
    eps = linf / 255
    x = np.arange(w) - 32.0
    supp = np.abs(x) <= half + 13
    mass = exact[0].sum()
    var_exact = (exact[0] * x * x).sum() / mass
    assert var_exact == pytest.approx((15 ** 2 - 1) / 12 + 28.5, abs=1e-9)
    var = (out[0] * x * x).sum() / out[0].sum()
    bound = eps * ((x[supp] ** 2).sum() + var_exact * supp.sum()) / (mass - eps * supp.sum())
    assert abs(var - var_exact) <= bound
    assert out[0].sum() == pytest.approx(mass, abs=eps * supp.sum())


def _scene(h=24, w=48):
    j, i = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u, v = (i + 0.5) / w, (j + 0.5) / h
    s = 0.05 + 0.6 * u * (1 - v) + 8.0 * np.exp(-(((u - 0.6) / 0.05) ** 2 + ((v - 0.4) / 0.08) ** 2))
    return np.stack([s, 0.8 * s, 0.5 + 0.0 * s], axis=-1).astype(np.float32)


def test_technique_matches_ideal_under_nv20():
    # Causes: the frame stored in 8 bits (≤ ½), the blur (≤ 1.25 per pass, weighted by the lerp
    # weight ½), the lerp constant in n/255 (≤ ½ · |B − S| ≤ ½), the lerp rounding (≤ ½) and
    # the metric's rounding of the ideal (≤ ½). Output size = scene size: the copy is exact.
    sc = _scene()
    size = (sc.shape[1], sc.shape[0])
    res = K.run(sc, size=size, exposures=(1.0, 0.25), variants=False)
    ref = K.ideal(sc, size=size, exposures=(1.0, 0.25))
    bound = 0.5 + K.LERP * PASS_BUDGET * len(SEQ) + 0.5 + 0.5 + 0.5
    for e in (1.0, 0.25):
        err = metrics.display_error(res.display[e], ref.display[e])
        assert err.max <= bound, (e, err, bound)
    assert res.passes == len(SEQ) + 2


def test_technique_fp32_under_refrast_is_nearly_exact():
    sc = _scene()
    size = (sc.shape[1], sc.shape[0])
    res = K.run(sc, size=size, exposures=(0.25,), precision="refrast", target_format="A32B32G32R32F",
                variants=False)
    ref = K.ideal(sc, size=size, exposures=(0.25,))
    # only the frame's 8-bit storage (≤ ½ step) and the metric (≤ ½) remain
    assert metrics.display_error(res.display[0.25], ref.display[0.25]).max <= 1.0


@pytest.mark.parametrize("profile", ["r200", "r300", "nv30", "nv25"])
def test_runs_under_other_profiles(profile):
    sc = _scene()
    size = (sc.shape[1], sc.shape[0])
    res = K.run(sc, size=size, exposures=(1.0,), precision=profile, variants=False)
    ref = K.ideal(sc, size=size, exposures=(1.0,))
    assert metrics.display_error(res.display[1.0], ref.display[1.0]).max <= 0.5 + 0.5 * 1.25 * 5 + 1.5


def test_pass_count_is_limited_to_eight():
    with pytest.raises(rg.Error):
        K.ideal(_scene(), size=(48, 24), passes=(0,) * 9)
    with pytest.raises(rg.Error):
        K.run(_scene(), size=(48, 24), passes=())


def test_geforce2_cannot_run_ps_1_1():
    with pytest.raises(rg.ProfileError):
        K.run(_scene(), size=(48, 24), exposures=(1.0,), precision="nv10")


def _gamma_error(x, d):
    """Largest |f(y) − f(x)| for |y − x| ≤ d, f = clamp(·)^(1/2.2) (display units, arrays)."""
    p = 1.0 / K.GAMMA
    lo = np.maximum(x - d, 0.0)
    with np.errstate(divide="ignore"):
        slope = np.where(lo > 0, p * lo ** (p - 1.0) * d, np.inf)
    err = np.minimum(d ** p, slope)           # f is concave and subadditive
    return np.where(lo >= 1.0, 0.0, err)


def test_rgbe8_variant_matches_its_ideal():
    # Causes, in 8-bit steps (w = ½, G = 4^(1/2.2)):
    # * RGBE8 storage: truncated mantissas decoded with +½, so |Δv| ≤ ½·2^(E−136) per texel,
    #   carried through the display encoding f (`_gamma_error`), for the frame (e) and the bloom
    #   source (e/4);
    # * the decode LUT texels rounded to 8 bits (≤ ½) and the texel entering n/255 (exact);
    # * the bloom source through 5 passes (≤ 1.25 each, an average: the largest source error
    #   bounds its output error), then ×G, and c1 = G/2 stored as n/255 (≤ ½·2 steps);
    # * the lerp constant and rounding (≤ ½ + ½) and the metric (≤ ½).
    from retrogpu.io.hdr import float_to_rgbe
    sc = _scene()
    size = (sc.shape[1], sc.shape[0])
    v = sc.astype(np.float64)
    codes = np.asarray(float_to_rgbe(v), dtype=np.int64)
    step = np.ldexp(1.0, codes[..., 3:4] - 136)
    res = K.run(sc, size=size, exposures=(1.0, 0.25), variant="rgbe8", variants=False)
    ref = K.ideal(sc, size=size, exposures=(1.0, 0.25), variant="rgbe8")
    w = K.LERP
    for e in (1.0, 0.25):
        frame = 255 * _gamma_error(e * v, 0.5 * e * step) + 0.5
        src = 255 * _gamma_error(e / K.HEADROOM * v, 0.5 * e / K.HEADROOM * step).max() + 0.5
        bloom = K.GAIN * (src + PASS_BUDGET * len(SEQ)) + 1.0
        bound = (1 - w) * frame + w * bloom + 0.5 + 0.5 + 0.5
        steps = metrics.display_steps(res.display[e], ref.display[e])
        assert np.all(steps <= bound), (e, steps.max(), bound.min())
    assert res.passes == len(SEQ) + 7


def test_rgbe8_headroom_brightens_the_bloom_of_bright_sources():
    # RGBA8 clips the frame at 1 before blurring; RGBE8 keeps two more stops, so around the bright
    # lobe (8x white at e = 1) its glow is brighter.
    sc = _scene()
    size = (sc.shape[1], sc.shape[0])
    res = K.run(sc, size=size, exposures=(1.0,))
    a, b = res.variants["rgba8"].display[1.0], res.variants["rgbe8"].display[1.0]
    assert (b - a).max() > 10 / 255
    assert set(res.variants) == {"rgba8", "rgbe8"}
