"""Every registered format against the exact Fraction reference (hypothesis + documented edges)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from fraction_ref import expected, same_bits
from hypothesis import given
from hypothesis import strategies as st

from retrogpu.formats import (ALL, FP16, FP24, FP24_TRUNC, FP32_FTZ, FX12, R200_FIXED, S9_NV, S9_NV_256, SNORM8,
                              SNORM8_NV, UNORM8, UNORM16, FixedFormat)
from retrogpu.testing import reals_for

NAMES = list(ALL)


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_quantize_float64_matches_fraction(name, data):
    fmt = ALL[name]
    x = data.draw(reals_for(fmt, allow_nan=False), label="x")
    got = fmt.quantize(np.float64(x))
    assert got.dtype == np.float64
    want = expected(fmt, x)
    assert same_bits(got, want), f"{name}.quantize({x!r}) = {got!r}, expected {want!r}"


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_quantize_float32_matches_fraction(name, data):
    fmt = ALL[name]
    x = data.draw(reals_for(fmt, width=32, allow_nan=False), label="x")
    got = fmt.quantize(np.float32(x))
    assert got.dtype == np.float32
    want = expected(fmt, x, np.float32)
    assert same_bits(np.float64(got), want), f"{name}.quantize(float32 {x!r}) = {got!r}, expected {want!r}"


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_encode_matches_fraction_codes(name, data):
    fmt = ALL[name]
    x = data.draw(reals_for(fmt, allow_nan=False), label="x")
    want = expected(fmt, x)
    code = fmt.encode(x)
    assert same_bits(fmt.decode(code), want)


# --- documented edge cases, values computed by hand from the definitions ---------------------

def q(fmt, x):
    return float(fmt.quantize(np.float64(x)))


def test_fixed_ties_to_even():
    # FX12: code = x * 1024; 0.5 -> 0, 1.5 -> 2, 2.5 -> 2, -1.5 -> -2
    assert [int(FX12.encode(k / 2048)) for k in (1, 3, 5, -3, -1)] == [0, 2, 2, -2, 0]
    # R200_FIXED (scale 256): 7.5/256 -> 8/256, 6.5/256 -> 6/256
    assert int(R200_FIXED.encode(7.5 / 256)) == 8 and int(R200_FIXED.encode(6.5 / 256)) == 6
    # SNORM8_NV (n/128)
    assert int(SNORM8_NV.encode(0.5 / 128)) == 0 and int(SNORM8_NV.encode(1.5 / 128)) == 2


def test_fixed_nearest_up_and_truncate():
    up = FixedFormat("T_UP", bits=8, scale=128, lo=-128, hi=127, rounding="nearest-up")
    tr = FixedFormat("T_TR", bits=8, scale=128, lo=-128, hi=127, rounding="truncate")
    halves = [k / 256 for k in (1, 3, -1, -3)]  # 0.5, 1.5, -0.5, -1.5 codes
    assert [int(up.encode(x)) for x in halves] == [1, 2, 0, -1]   # floor(v + 1/2)
    assert [int(tr.encode(x)) for x in halves] == [0, 1, 0, -1]   # toward zero
    assert int(tr.encode(0.999 / 128)) == 0 and int(tr.encode(-1.999 / 128)) == -1


def test_fixed_saturation_and_signed_ranges():
    assert q(UNORM8, -0.5) == 0.0 and q(UNORM8, 7.0) == 1.0 and q(UNORM16, 2.0) == 1.0
    assert q(S9_NV, -3.0) == -1.0 and q(S9_NV, 3.0) == 1.0
    assert q(S9_NV_256, -3.0) == -256 / 255 and int(S9_NV_256.encode(-1.002)) == -256
    assert q(SNORM8_NV, 1.0) == 127 / 128 and q(SNORM8_NV, -1.0) == -1.0
    assert q(FX12, 5.0) == 2047 / 1024 and q(FX12, -5.0) == -2.0
    assert q(R200_FIXED, 8.0) == 2047 / 256 and q(R200_FIXED, -9.0) == -8.0
    # D3D10 SNORM: codes -128 and -127 both decode to -1.0
    assert SNORM8.decode(-128) == -1.0 and SNORM8.decode(-127) == -1.0 and SNORM8.decode(127) == 1.0


def test_fixed_specials():
    for fmt in (UNORM8, S9_NV, FX12, SNORM8):
        assert same_bits(q(fmt, math.nan), 0.0)          # NaN -> 0 (NV_fragment_program fx12)
        assert same_bits(q(fmt, -0.0), 0.0)              # no negative zero in fixed point
        assert q(fmt, math.inf) == fmt.max_value and q(fmt, -math.inf) == fmt.min_value


def test_fixed_float64_rounded_once():
    # 0.5/255 + tiny: the exact product is just above the tie 0.5, float64 x*255 rounds to it.
    x = math.nextafter(0.5 / 255, 1.0)
    assert int(UNORM8.encode(x)) == (1 if expected(UNORM8, x) > 0 else 0)
    # A float64 with x*1024 = 2.5 + 2**-44: nearest is 3, a tie-to-even on a rounded product gives 2.
    # (FX12 itself has a tie window of 2**-20 codes; the exact rule is FX12 without it.)
    exact_fx12 = dataclasses.replace(FX12, name="FX12_EXACT", tie_window=0.0)
    x = (2.5 + 2.0**-44) / 1024
    assert int(exact_fx12.encode(x)) == 3
    assert int(FX12.encode(x)) == 2   # inside the window: the tie 2.5, to even


def test_fp24_rounding_flush_overflow():
    eps = 2.0**-16
    assert q(FP24, 1 + eps / 2) == 1.0                   # tie -> even
    assert q(FP24, 1 + 3 * eps / 2) == 1 + 2 * eps       # tie -> even (up)
    assert q(FP24_TRUNC, 1 + 3 * eps / 2) == 1 + eps     # truncation
    assert q(FP24_TRUNC, -(1 + 3 * eps / 2)) == -(1 + eps)
    tiny = 2.0**-62                                       # min normal (bias 63)
    assert q(FP24, tiny) == tiny
    assert same_bits(q(FP24, tiny / 2), 0.0) and same_bits(q(FP24, -tiny / 2), -0.0)   # flush keeps sign
    assert q(FP24, tiny * (1 - 2.0**-18)) == tiny        # rounds up to min normal before the flush
    assert same_bits(q(FP24_TRUNC, -tiny * (1 - 2.0**-18)), -0.0)
    big = 2.0**63 * (2 - eps)                             # max value
    assert FP24.max_value == big
    assert q(FP24, big + 2.0**45) == big                  # below the overflow tie (half ulp = 2**46)
    assert q(FP24, big + 2.0**46) == math.inf             # the tie: max has an odd mantissa, even is 2**64
    assert q(FP24_TRUNC, 2.0**64 * (1 - 2.0**-30)) == big
    assert q(FP24_TRUNC, 2.0**64) == math.inf


def test_fp16_and_fp32_ftz_edges():
    assert q(FP16, 65519.99) == 65504 and q(FP16, 65520) == math.inf
    assert q(FP16, 2.0**-25) == 0 and q(FP16, 3 * 2.0**-25) == 2.0**-23
    assert q(FP16, 2.0**-25 * (1 + 2.0**-40)) == 2.0**-24
    assert same_bits(q(FP16, -2.0**-26), -0.0)
    assert same_bits(q(FP32_FTZ, 2.0**-130), 0.0) and same_bits(q(FP32_FTZ, -2.0**-127), -0.0)
    assert q(FP32_FTZ, 2.0**-126) == 2.0**-126
