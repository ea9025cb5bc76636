"""Exact reference roundings written with fractions.Fraction, independent of retrogpu's code.

Only the definitions are shared with the code under test (the format parameters: scale, code
range, exponent widths); the arithmetic is exact rational arithmetic.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np


def floor_log2(a: Fraction) -> int:
    """The integer e with 2**e <= a < 2**(e+1), for a > 0."""
    e = a.numerator.bit_length() - a.denominator.bit_length()
    if Fraction(2) ** e > a:
        e -= 1
    if Fraction(2) ** (e + 1) <= a:
        e += 1
    return e


def round_integer(v: Fraction, rounding: str) -> int:
    if rounding == "nearest-even":
        return round(v)  # Fraction.__round__ rounds half to even
    if rounding == "nearest-up":
        return math.floor(v + Fraction(1, 2))
    if rounding == "truncate":
        return math.trunc(v)
    raise AssertionError(rounding)


def snap_ties(v: Fraction, window) -> Fraction:
    """v, or the half-code k + 1/2 when |v - (k + 1/2)| <= window (the tie window, in codes)."""
    if not window:
        return v
    half = math.floor(v) + Fraction(1, 2)
    return half if abs(v - half) <= Fraction(window) else v


def fixed_code(x: float, scale: int, lo: int, hi: int, rounding: str, window=0.0) -> int:
    """The code a fixed-point format stores for the real x (NaN -> 0, inf saturates); values within
    ``window`` codes of a half-code are rounded as that exact tie."""
    if math.isnan(x):
        return 0
    if math.isinf(x):
        return hi if x > 0 else lo
    n = round_integer(snap_ties(Fraction(x) * scale, window), rounding)
    return min(max(n, lo), hi)


def float_round(v: Fraction, man: int, emin: int, emax: int, denormals: bool, rounding: str,
                overflow: str = "inf"):
    """Round the exact rational v to a binary float format; returns a Fraction or +-math.inf.
    Flush rule: round with an unbounded exponent, then results below 2**emin become 0."""
    if v == 0:
        return Fraction(0)
    sign = -1 if v < 0 else 1
    a = abs(v)
    e = floor_log2(a)
    if denormals:
        e = max(e, emin)
    q = Fraction(2) ** (e - man)
    n = round_integer(a / q, "truncate" if rounding == "truncate" else "nearest-even")
    res = n * q
    if not denormals and res < Fraction(2) ** emin:
        res = Fraction(0)
    maxv = Fraction(2) ** emax * (2 - Fraction(1, 2**man))
    if res > maxv:
        return sign * (math.inf if overflow == "inf" else maxv)
    return sign * res


def to_float32(v: Fraction) -> float:
    """The float32 nearest to v (ties to even), as a Python float, exactly (no double rounding)."""
    r = float_round(v, 23, -126, 127, True, "nearest-even")
    return float(r) if not isinstance(r, Fraction) else float(r)


def expected_fixed(fmt, x: float, dtype=np.float64):
    """What fmt.quantize(dtype(x)) must return, as a Python float."""
    code = fixed_code(x, fmt.scale, fmt.lo, fmt.hi, fmt.rounding, fmt.tie_window)
    exact = Fraction(code, fmt.scale)
    return to_float32(exact) if dtype == np.float32 else float(exact)


def expected_float(fmt, x: float) -> float:
    """What fmt.quantize(x) must return for a non-NaN x, as a Python float (signed zeros kept)."""
    if math.isinf(x):
        return x
    r = float_round(Fraction(x), fmt.man_bits, 1 - fmt.bias, 2**fmt.exp_bits - 2 - fmt.bias,
                    fmt.denormals, fmt.rounding, fmt.overflow)
    out = float(r) if isinstance(r, Fraction) else r
    return math.copysign(out, x) if out == 0 else out


def expected(fmt, x: float, dtype=np.float64) -> float:
    if hasattr(fmt, "scale"):
        return expected_fixed(fmt, x, dtype)
    return expected_float(fmt, x)


def same_bits(a: float, b: float) -> bool:
    """Equal as float64 bit patterns (so -0 != +0, and NaN == NaN only with the same payload)."""
    return np.float64(a).view(np.uint64) == np.float64(b).view(np.uint64)
