"""The numba kernels round bit for bit like ``fmt.quantize``, for every registered format."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numba import njit

from retrogpu.formats import ALL, FP16, FixedFormat, FloatFormat, kernels
from retrogpu.testing import reals_for

NAMES = list(ALL)


def bits(a):
    a = np.asarray(a)
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


@njit(cache=True)
def _caller(xs, row):
    # quantize_scalar called from other njit code, as executors do
    out = np.empty_like(xs)
    for i in range(xs.shape[0]):
        out[i] = kernels.quantize_scalar(xs[i] * 1.0, row)
    return out


def test_row_layout():
    for fmt in ALL.values():
        row = fmt.kernel_row()
        assert row.dtype == np.float64 and row.shape == (kernels.ROW_LEN,) and row.flags.c_contiguous
        row[0] = 99.0  # a fresh copy each call: mutation does not leak into the format
        assert fmt.kernel_row()[0] != 99.0


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_scalar_and_inplace_match_quantize(name, data):
    fmt = ALL[name]
    row = fmt.kernel_row()
    xs = data.draw(st.lists(reals_for(fmt), min_size=1, max_size=8), label="xs")
    x64 = np.array(xs, dtype=np.float64)
    want64 = fmt._reference_quantize(x64)
    got_scalar = np.array([kernels.quantize_scalar(v, row) for v in x64])
    assert np.array_equal(bits(got_scalar), bits(want64)), (xs, got_scalar, want64)
    buf = x64.copy()
    kernels.quantize_inplace(buf, row)
    assert np.array_equal(bits(buf), bits(want64))
    assert np.array_equal(bits(_caller(x64, row)), bits(want64))
    x32 = np.array(data.draw(st.lists(reals_for(fmt, width=32), min_size=1, max_size=8)), dtype=np.float32)
    buf32 = x32.copy()
    kernels.quantize_inplace(buf32, row)
    ref = fmt._reference_quantize(x32)
    assert np.array_equal(bits(buf32), bits(ref)), (x32, buf32, ref)


@pytest.mark.parametrize("name", NAMES)
def test_inplace_matches_quantize_on_large_tiles(name):
    fmt = ALL[name]
    rng = np.random.default_rng(hash(name) % 2**32)
    n = 100_000
    x = np.concatenate([
        rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64),
        np.exp(rng.uniform(-60, 60, n)) * rng.choice([-1, 1], n),
        rng.uniform(fmt.min_value - 1, fmt.max_value + 1, n),
    ])
    buf = x.copy()
    kernels.quantize_inplace(buf, fmt.kernel_row())
    ref64 = fmt._reference_quantize(x)
    assert np.array_equal(bits(buf), bits(ref64))
    # the public quantize on large arrays (parallel kernel), fresh and into a reused buffer
    assert np.array_equal(bits(fmt.quantize(x)), bits(ref64))
    out = np.empty_like(x)
    assert fmt.quantize(x, out=out) is out and np.array_equal(bits(out), bits(ref64))
    x32 = rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32).view(np.float32)
    buf32 = x32.copy()
    kernels.quantize_inplace(buf32, fmt.kernel_row())
    ref = fmt._reference_quantize(x32)
    assert np.array_equal(bits(buf32), bits(ref))
    assert np.array_equal(bits(fmt.quantize(x32)), bits(ref))
    kernels.quantize_array(x32, x32, fmt.kernel_row())  # in place
    assert np.array_equal(bits(x32), bits(ref))


def test_custom_formats_use_the_same_kernel():
    # formats outside the registry go through the same compiled kernel (data, not code)
    odd = FixedFormat("ODD", bits=11, scale=1000, lo=-1000, hi=1000, rounding="nearest-up")
    fp8 = FloatFormat("E4M3ish", exp_bits=4, man_bits=3, denormals=True, overflow="saturate")
    x = np.linspace(-600, 600, 20001)
    for fmt in (odd, fp8):
        buf = x.copy()
        kernels.quantize_inplace(buf, fmt.kernel_row())
        assert np.array_equal(bits(buf), bits(fmt._reference_quantize(x)))
        assert np.array_equal(bits(fmt.quantize(x)), bits(buf))
    assert fp8.quantize(1e9) == fp8.max_value and fp8.quantize(-np.inf) == -np.inf


def test_q16_and_q16_array_in_place():
    x = np.array([0.0, -0.0, 1.0, 65519.0, 65520.0, 2.0**-25, 3 * 2.0**-25, -1e-30, np.inf, -np.inf],
                 dtype=np.float32)
    x = np.concatenate([x, np.array([0x7F800001, 0xFFC00001, 0x7FBFFFFF], np.uint32).view(np.float32)])
    with np.errstate(all="ignore"):
        want = x.astype(np.float16).astype(np.float32)
    # Called from Python, q16's float32 result is boxed as a Python float, which quiets signalling
    # NaNs on the way; so one-at-a-time calls are compared on the non-NaN inputs only.
    ok = ~np.isnan(x)
    one = np.array([kernels.q16(v) for v in x[ok]], dtype=np.float32)
    assert np.array_equal(bits(one), bits(want[ok]))
    buf = x.copy()
    kernels.q16_array(buf, buf)  # out may alias x
    assert np.array_equal(bits(buf), bits(want))
    assert FP16.quantize(x).dtype == np.float32


@pytest.mark.parametrize("name", NAMES)
def test_encode_decode_arrays_match_reference(name):
    fmt = ALL[name]
    rng = np.random.default_rng(len(name))
    n = 50_000
    x = np.concatenate([
        rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64),
        np.exp(rng.uniform(-60, 60, n)) * rng.choice([-1, 1], n),
        rng.uniform(fmt.min_value - 1, fmt.max_value + 1, n),
        [0.0, -0.0, np.inf, -np.inf, fmt.max_value, fmt.min_value, fmt.min_subnormal],
    ])
    x32 = np.concatenate([rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32).view(np.float32),
                          rng.uniform(-2, 2, n).astype(np.float32)])
    for arr in (x, x32):
        codes = fmt.encode(arr)  # the parallel numba path (large array)
        ref = fmt._reference_encode(arr)
        assert codes.dtype == ref.dtype and codes.shape == arr.shape
        assert np.array_equal(codes, ref)
    if isinstance(fmt, FloatFormat):
        codes = rng.integers(0, 2**fmt.bits, 200_000)
        got, want = fmt.decode(codes), fmt._reference_decode(codes)
        assert np.array_equal(bits(got), bits(want))
