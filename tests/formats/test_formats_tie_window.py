"""The tie window of the ALU/combiner fixed formats (``FixedFormat.tie_window``).

Expected values come from exact rational arithmetic (fractions.Fraction): the hardware computes on
integer codes, so combiner-domain values like n/255 - 1/2 are exact ties there.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest
from fraction_ref import expected, same_bits

from retrogpu.errors import FormatError
from retrogpu.formats import ALL, FX12, R200_FIXED, S9_NV, S9_NV_256, FixedFormat, kernels

ALU = (S9_NV, S9_NV_256, FX12, R200_FIXED)
WINDOW = 2.0**-20


def bits(a):
    a = np.asarray(a)
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


def exact_variant(fmt):
    return dataclasses.replace(fmt, name=fmt.name + "_EXACT", tie_window=0.0)


def half_even_code(v: Fraction, fmt) -> int:
    """round-half-even of the exact code v (Fraction.__round__), saturated."""
    return min(max(round(v), fmt.lo), fmt.hi)


def test_only_alu_formats_have_a_window():
    for fmt in ALL.values():
        want = WINDOW if fmt in ALU else 0.0
        assert getattr(fmt, "tie_window", 0.0) == want, fmt.name
        if isinstance(fmt, FixedFormat):
            assert fmt.kernel_row()[5] == want  # ROW_TIE_WINDOW travels in the kernel row


def _combiner_inputs():
    n = np.arange(-255, 256)
    v = n / 255.0  # float64 nearest to n/255, as the executor holds it
    return n, v - 0.5, v * 0.5


@pytest.mark.parametrize("fmt", (S9_NV, S9_NV_256), ids=lambda f: f.name)
def test_combiner_ties_round_half_even(fmt):
    # bias_by_negative_one_half / ADDSIGNED: code n - 127.5; scale_by_one_half: code n / 2
    n, biased, halved = _combiner_inputs()
    row = fmt.kernel_row()
    for xs, exact in ((biased, [Fraction(int(k), 255) - Fraction(1, 2) for k in n]),
                      (halved, [Fraction(int(k), 255) / 2 for k in n])):
        want = np.array([half_even_code(e * 255, fmt) / 255 for e in exact])
        assert np.array_equal(bits(fmt.quantize(xs)), bits(want))                       # numpy
        assert np.array_equal(bits([fmt.quantize(float(x)) for x in xs]), bits(want))   # scalars
        assert np.array_equal(bits([kernels.quantize_scalar(x, row) for x in xs]), bits(want))
        buf = xs.copy()
        kernels.quantize_inplace(buf, row)
        assert np.array_equal(bits(buf), bits(want))
        codes = np.array([half_even_code(e * 255, fmt) for e in exact])
        assert np.array_equal(fmt.encode(xs), codes)
    # the combiners engineer's case: (253/255) * 1/2 is the tie 126.5 -> 126
    assert fmt.quantize((253 / 255) * 0.5) == 126 / 255


def test_without_the_window_float64_noise_decides_ties():
    # the defect the window fixes: the exact rounding of the float64 input misses half-even ties
    n, biased, halved = _combiner_inputs()
    exact = exact_variant(S9_NV)
    want = np.array([half_even_code(Fraction(int(k), 255) / 2 * 255, S9_NV) for k in n])
    wrong = exact.encode(halved) != want
    assert wrong.any() and int(exact.encode((253 / 255) * 0.5)) == 127


def _window_edges(fmt, dtype):
    """(k + 1/2 +- w) / scale for every code k, and the floats next to them."""
    k = np.arange(fmt.lo - 1, fmt.hi + 1, dtype=np.float64)
    base = []
    for side in (-1.0, 1.0):
        for frac in (1.0, 0.5, 2.0):
            base.append((k + 0.5 + side * frac * fmt.tie_window) / fmt.scale)
    base.append((k + 0.5) / fmt.scale)
    x = np.concatenate(base).astype(dtype)
    out = [x]
    y = x.copy()
    z = x.copy()
    for _ in range(3):
        y = np.nextafter(y, np.array(np.inf, dtype))
        z = np.nextafter(z, np.array(-np.inf, dtype))
        out += [y, z]
    x = np.concatenate(out)
    return np.concatenate([x, -x])


@pytest.mark.parametrize("fmt", ALU + (FixedFormat("ODD_UP", bits=11, scale=1000, lo=-1000, hi=1000,
                                                   rounding="nearest-up", tie_window=2.0**-10),),
                         ids=lambda f: f.name)
def test_window_edges_numba_numpy_fraction(fmt):
    for dtype in (np.float64, np.float32):
        x = _window_edges(fmt, dtype)
        ref = fmt._reference_quantize(x)
        buf = x.copy()
        kernels.quantize_inplace(buf, fmt.kernel_row())
        assert np.array_equal(bits(buf), bits(ref))
        big = np.resize(x, max(x.size, 5000))  # >= 4096: the parallel kernel
        assert np.array_equal(bits(fmt.quantize(big)), bits(fmt._reference_quantize(big)))
        assert np.array_equal(fmt.encode(big), fmt._reference_encode(big))
        if dtype == np.float64:
            row = fmt.kernel_row()
            got = np.array([kernels.quantize_scalar(v, row) for v in x])
            assert np.array_equal(bits(got), bits(ref))
        sample = x[:: max(1, x.size // 3000)]
        for v, r in zip(sample.tolist(), ref[:: max(1, x.size // 3000)].tolist()):
            assert same_bits(r, expected(fmt, v, dtype)), (fmt.name, v)


@pytest.mark.parametrize("fmt", ALU, ids=lambda f: f.name)
def test_window_changes_nothing_away_from_ties(fmt):
    rng = np.random.default_rng(fmt.scale + fmt.hi)
    m = 200_000
    k = rng.integers(fmt.lo - 1, fmt.hi + 1, m).astype(np.float64)
    # at least 1e-6 codes from k + 1/2 (float64 noise at these magnitudes is ~1e-12 codes)
    delta = np.exp(rng.uniform(np.log(1e-6), np.log(0.5), m)) * rng.choice([-1.0, 1.0], m)
    x = np.concatenate([(k + 0.5 + delta) / fmt.scale, rng.uniform(fmt.min_value - 1, fmt.max_value + 1, m)])
    dist = np.abs(np.abs(x) * fmt.scale - (np.floor(np.abs(x) * fmt.scale) + 0.5))
    x = x[dist >= 1e-6]
    exact = exact_variant(fmt)
    want = exact._reference_quantize(x)
    assert np.array_equal(bits(fmt._reference_quantize(x)), bits(want))
    buf = x.copy()
    kernels.quantize_inplace(buf, fmt.kernel_row())
    assert np.array_equal(bits(buf), bits(want))


@pytest.mark.parametrize("kwargs", [dict(tie_window=-2.0**-20), dict(tie_window=3e-7), dict(tie_window=0.5),
                                    dict(tie_window=float("nan")), dict(tie_window="small"),
                                    dict(tie_window=2.0**-20, rounding="truncate")])
def test_bad_tie_window(kwargs):
    with pytest.raises(FormatError):
        FixedFormat("BAD", bits=9, scale=255, lo=-255, hi=255, **kwargs)
