"""FP16 against numpy's float16 cast (float32 inputs) and an exact reference (float64 inputs).

The full 2**32 float32 sweep is `bench/fp16_sweep.py`; here: all 2**16 halves, every midpoint
between adjacent halves with its two float32 neighbours, and large random samples.
"""

from __future__ import annotations

import numpy as np
from fraction_ref import expected_float

from retrogpu.formats import FP16, kernels

ALL_HALVES = np.arange(2**16, dtype=np.uint32).astype(np.uint16).view(np.float16)


def numpy_round_trip(x32):
    with np.errstate(all="ignore"):
        return x32.astype(np.float16).astype(np.float32)


def assert_same_bits32(got, want, x):
    assert got.dtype == np.float32
    bad = np.flatnonzero(got.view(np.uint32) != want.view(np.uint32))
    assert bad.size == 0, (f"{bad.size} mismatches, first: x={x[bad[0]]!r} "
                           f"(bits {x.view(np.uint32)[bad[0]]:#010x}) got {got[bad[0]]!r} want {want[bad[0]]!r}")


def all_paths32(x32):
    """FP16 on float32 through every path: the public API (numba q16_array for big arrays),
    the numpy reference, quantize_inplace, and q16 one value at a time (a sample)."""
    out = {"quantize": FP16.quantize(x32), "reference": FP16._reference_quantize(x32)}
    buf = x32.copy()
    kernels.quantize_inplace(buf, FP16.kernel_row())
    out["quantize_inplace"] = buf
    return out


def test_every_half_is_a_fixed_point():
    with np.errstate(invalid="ignore"):
        x32 = ALL_HALVES.astype(np.float32)
    for path, got in all_paths32(x32).items():
        assert_same_bits32(got, x32, x32)
    # encode gives back the 2**16 patterns (NaN payloads included), decode matches numpy's widening
    assert np.array_equal(FP16.encode(x32), ALL_HALVES.view(np.uint16))
    with np.errstate(invalid="ignore"):
        widened = ALL_HALVES.astype(np.float64)
    assert np.array_equal(FP16.decode(np.arange(2**16)).view(np.uint64), widened.view(np.uint64))


def _midpoints32():
    h = ALL_HALVES.view(np.uint16)
    finite = h[(h & 0x7C00) != 0x7C00]
    finite = finite[(finite & 0x7FFF) != 0x7BFF]  # the max: its "next" is the overflow threshold below
    lo = finite.view(np.float16).astype(np.float64)
    hi = (finite + 1).astype(np.uint16).view(np.float16).astype(np.float64)
    mid = (lo + hi) / 2  # exact: 12 significant bits
    mid = np.concatenate([mid, [65520.0, -65520.0]])  # the overflow tie
    m32 = mid.astype(np.float32)
    assert np.array_equal(m32.astype(np.float64), mid)
    below = np.nextafter(m32, np.float32(-np.inf))
    above = np.nextafter(m32, np.float32(np.inf))
    return np.concatenate([m32, below, above])


def test_midpoints_and_neighbours_float32():
    x32 = _midpoints32()
    want = numpy_round_trip(x32)
    for path, got in all_paths32(x32).items():
        assert_same_bits32(got, want, x32)
    k = np.arange(0, x32.size, 97)
    one = np.array([kernels.q16(v) for v in x32[k]], dtype=np.float32)
    assert_same_bits32(one, want[k], x32[k])


def test_midpoints_and_neighbours_float64_exact():
    mid = _midpoints32().astype(np.float64)[: _midpoints32().size // 3]
    x = np.concatenate([mid, np.nextafter(mid, -np.inf), np.nextafter(mid, np.inf)])
    got = FP16.quantize(x)
    assert got.dtype == np.float64
    # numpy's float64 -> float16 cast rounds once (checked against the exact reference below)
    with np.errstate(all="ignore"):
        via_numpy = x.astype(np.float16).astype(np.float64)
    assert np.array_equal(got.view(np.uint64), via_numpy.view(np.uint64))
    # the exact Fraction reference on a strided subset (ties and both float64 neighbours)
    for i in range(0, x.size, 23):
        want = expected_float(FP16, float(x[i]))
        assert np.float64(want).view(np.uint64) == got[i].view(np.uint64), (x[i], got[i], want)
    # a float64 just above a tie must not be double-rounded through float32
    t = np.nextafter(np.float64(1 + 2.0**-11), 2.0)
    assert FP16.quantize(t) == 1 + 2.0**-10 and np.float32(t) == 1 + 2.0**-11


def test_random_float32_bit_patterns():
    rng = np.random.default_rng(20040101)
    x32 = rng.integers(0, 2**32, 2_000_000, dtype=np.uint64).astype(np.uint32).view(np.float32)
    mixed = (np.exp(rng.uniform(np.log(1e-9), np.log(1e6), 500_000)) * rng.choice([-1, 1], 500_000))
    x32 = np.concatenate([x32, mixed.astype(np.float32)])
    want = numpy_round_trip(x32)
    for path, got in all_paths32(x32).items():
        assert_same_bits32(got, want, x32)


def test_random_float64():
    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2**64, 300_000, dtype=np.uint64)
    logu = np.exp(rng.uniform(np.log(1e-10), np.log(1e6), 300_000)) * rng.choice([-1, 1], 300_000)
    x = np.concatenate([bits.view(np.float64), logu])
    got = FP16.quantize(x)
    with np.errstate(all="ignore"):
        want = x.astype(np.float16).astype(np.float64)
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
    buf = x.copy()
    kernels.quantize_inplace(buf, FP16.kernel_row())
    assert np.array_equal(buf.view(np.uint64), want.view(np.uint64))
    for i in range(300_000, x.size, 997):
        assert np.float64(expected_float(FP16, float(x[i]))) == got[i]
