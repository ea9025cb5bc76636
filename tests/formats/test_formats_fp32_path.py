"""The FP32 rounding of float64 tiles (`quantize_inplace`'s float32-conversion fast path) gives the
bits of the Fraction-free numpy reference on the whole binary32 exponent range: subnormals, the
overflow threshold, exact ties, and every NaN class."""

import numpy as np

from retrogpu.formats import FP32, FP32_FTZ, kernels


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _values():
    rng = np.random.default_rng(32)
    n = 200_000
    mant = rng.integers(0, 2**52, n, dtype=np.int64)
    exps = rng.integers(1023 - 160, 1023 + 131, n)          # 2**-160 .. 2**130
    sign = rng.integers(0, 2, n, dtype=np.int64) << 63
    x = (sign | (exps << 52) | mant).view(np.float64)
    # exact ties between neighbouring binary32 values (the 29 dropped bits are 1000...0)
    tie_mant = (rng.integers(0, 2**23, n, dtype=np.int64) << 29) | (1 << 28)
    ties = ((exps << 52) | tie_mant).view(np.float64)
    specials = np.array([0.0, -0.0, np.inf, -np.inf, 2.0**-149, 2.0**-150, -(2.0**-150), 3 * 2.0**-151,
                         2.0**-126, 2.0**-126 - 2.0**-150, (2 - 2.0**-23) * 2.0**127,
                         (2 - 2.0**-24) * 2.0**127, (2 - 2.0**-25) * 2.0**127, 2.0**128, 1e-300, 5e-324])
    nans = np.array([0x7FF0000000000001, 0x7FF8000000000000, 0x7FF0000020000000, 0x7FF0000010000000,
                     -0x0008000000000001, -0x000FFFFFFFFFFFFF], dtype=np.int64).view(np.float64)
    return np.concatenate([x, ties, specials, nans])


def test_fp32_tiles_match_the_reference():
    x = _values()
    for fmt in (FP32, FP32_FTZ):              # FP32_FTZ takes the generic path: a control
        buf = x.copy()
        kernels.quantize_inplace(buf, fmt.kernel_row())
        assert np.array_equal(_bits(buf), _bits(fmt._reference_quantize(x.copy()))), fmt.name


def test_fp32_rounding_is_the_float32_value_set():
    # independent of the reference: finite non-NaN results are float32 values, nearest-even
    x = _values()
    x = x[np.isfinite(x)]
    buf = x.copy()
    kernels.quantize_inplace(buf, FP32.kernel_row())
    with np.errstate(over="ignore"):
        want = x.astype(np.float32).astype(np.float64)
    assert np.array_equal(_bits(buf), _bits(want))


def test_the_arithmetic_rounding_equals_round_fp32_on_arithmetic_results():
    # round_fp32_arith is the bare float32 conversion: equal to round_fp32 on every value that
    # is not a signalling NaN, which covers whatever an add or multiply returns (quiet NaNs)
    x = _values()
    quiet = ~np.isnan(x) | ((x.view(np.int64) >> 51) & 1).astype(bool)
    with np.errstate(invalid="ignore"):
        nans = np.array([np.inf - np.inf, np.inf * 0.0, x[~quiet][0] + 1.0, -x[~quiet][1] * 2.0])
    y = np.concatenate([x[quiet], nans])
    got = np.array([kernels.round_fp32_arith(v) for v in y[::50]])
    want = np.array([kernels.round_fp32(v) for v in y[::50]])
    assert np.array_equal(_bits(got), _bits(want))
    # and the two differ where they may: a signalling NaN keeps its quiet bit clear in round_fp32
    s = x[~quiet][0]
    assert _bits(kernels.round_fp32(s)) != _bits(kernels.round_fp32_arith(s))
