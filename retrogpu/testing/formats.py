"""Hypothesis strategies for retrogpu's number formats, for the suite and for users' own tests.

- ``values(fmt)``: values exactly representable in ``fmt`` (as Python floats), seeded with ±0, the
  extremes, the smallest normal and subnormal values, and ±inf/NaN where the format has them.
- ``reals_for(fmt)``: real inputs (Python floats) concentrated where rounding is decided: exact
  midpoints between neighbouring representable values and the floats next to them, the range
  edges (overflow threshold, flush threshold, saturation), the edges of a fixed format's
  ``tie_window``, plus ordinary floats.

Examples
--------
>>> from hypothesis import given
>>> from retrogpu.formats import FP16
>>> from retrogpu.testing import values, reals_for
>>> @given(reals_for(FP16))
... def test_idempotent(x):
...     q = FP16.quantize(x)
...     assert FP16.quantize(q) == q or q != q
>>> test_idempotent()
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from ..formats import FixedFormat, FloatFormat
from ..formats.registry import by_name

__all__ = ["values", "reals_for"]


def _fixed_value(fmt: FixedFormat, code: int) -> float:
    return float(fmt.decode(code))


def values(fmt, *, allow_nan: bool = True, allow_infinity: bool = True) -> st.SearchStrategy[float]:
    """Values exactly representable in ``fmt`` (a format or a registered name), as Python floats.

    For fixed-point formats "representable" means the float64 nearest to ``code / scale`` (what
    ``quantize`` returns for float64 input). Fixed formats have no inf or NaN.

    Parameters
    ----------
    fmt : Format or str
    allow_nan, allow_infinity : bool
        Include NaN (float formats; various payloads) and ±inf.
    """
    fmt = by_name(fmt)
    if isinstance(fmt, FixedFormat):
        seeds = sorted({0, fmt.lo, fmt.hi, 1 if fmt.hi >= 1 else 0, -1 if fmt.lo < 0 else 0,
                        min(fmt.scale, fmt.hi), max(-fmt.scale, fmt.lo)})
        codes = st.one_of(st.sampled_from(seeds), st.integers(fmt.lo, fmt.hi))
        return codes.map(lambda c: _fixed_value(fmt, c))
    assert isinstance(fmt, FloatFormat)
    seeds = [0.0, -0.0, fmt.max_value, -fmt.max_value, fmt.min_normal, -fmt.min_normal,
             fmt.min_subnormal, -fmt.min_subnormal, 1.0, -1.0]
    if fmt.denormals:  # the largest subnormal
        seeds += [fmt.min_normal - fmt.min_subnormal, fmt.min_subnormal - fmt.min_normal]
    if allow_infinity:
        seeds += [math.inf, -math.inf]
    top = 2**fmt.exp_bits - 1

    def decode(code: int) -> float:
        return float(fmt.decode(code))

    codes = st.integers(0, 2**fmt.bits - 1)
    if not allow_nan or not allow_infinity:
        def ok(code: int) -> bool:
            special = (code >> fmt.man_bits) & top == top
            if not special:
                return True
            is_nan = code & (2**fmt.man_bits - 1) != 0
            return allow_nan if is_nan else allow_infinity
        codes = codes.filter(ok)
    strategies = [st.sampled_from(seeds), codes.map(decode)]
    if allow_nan:
        strategies.append(st.just(math.nan))
    return st.one_of(*strategies)


def _next(x: float, steps: int) -> float:
    for _ in range(abs(steps)):
        x = math.nextafter(x, math.inf if steps > 0 else -math.inf)
    return x


def _midpoints_fixed(fmt: FixedFormat):
    def mid(code: int) -> float:
        return float(Fraction(2 * code + 1, 2 * fmt.scale))
    return st.integers(fmt.lo - 1, fmt.hi).map(mid)


def _midpoints_float(fmt: FloatFormat):
    def mid(v: float) -> float:
        if not math.isfinite(v):
            return v
        up = v + float(fmt.ulp(v)) if v >= 0 else v - float(fmt.ulp(v))
        return (v + up) / 2  # exact: man_bits + 1 <= 24 bits
    return values(fmt, allow_nan=False, allow_infinity=False).map(mid)


def _edges(fmt) -> list[float]:
    out = [0.0, -0.0, 1.0, -1.0, 0.5, math.inf, -math.inf, math.nan, 1e300, -1e300, 5e-324, -5e-324]
    if isinstance(fmt, FixedFormat):
        for code in (fmt.lo, fmt.hi, 0, 1, -1):
            for half in (-1, 1):
                out.append(float(Fraction(2 * code + half, 2 * fmt.scale)))
            out.append(float(Fraction(code, fmt.scale)))
    else:
        big = fmt.max_value + float(fmt.ulp(fmt.max_value)) / 2  # overflow threshold (a tie)
        out += [fmt.max_value, big, 2 * big - fmt.max_value, fmt.min_normal, fmt.min_subnormal,
                fmt.min_subnormal / 2, 1.5 * fmt.min_subnormal, fmt.min_normal * (1 - fmt.epsilon / 2),
                fmt.min_normal / 2, 1 + fmt.epsilon / 2, 1 + 1.5 * fmt.epsilon]
        out += [-v for v in out if math.isfinite(v) and v > 0]
    return out


def reals_for(fmt, *, width: int = 64, allow_nan: bool = True,
              allow_infinity: bool = True) -> st.SearchStrategy[float]:
    """Real inputs for rounding tests of ``fmt``: ties, their neighbours and range edges.

    Parameters
    ----------
    fmt : Format or str
    width : {64, 32}
        64 gives any float64; 32 gives values exactly representable in float32 (ties that are not
        float32-representable become their float32 neighbours).
    allow_nan, allow_infinity : bool
    """
    fmt = by_name(fmt)
    if width not in (32, 64):
        raise ValueError("width must be 32 or 64")
    mids = _midpoints_fixed(fmt) if isinstance(fmt, FixedFormat) else _midpoints_float(fmt)
    near = st.tuples(mids, st.integers(-3, 3)).map(lambda t: _next(t[0], t[1]))
    edges = st.sampled_from(_edges(fmt))
    edge_near = st.tuples(edges, st.integers(-2, 2)).map(
        lambda t: _next(t[0], t[1]) if math.isfinite(t[0]) else t[0])
    lo = max(fmt.min_value * 1.25, -1e300) if fmt.min_value < 0 else -0.25
    inside = st.floats(min_value=lo, max_value=min(fmt.max_value * 1.25, 1e300), allow_nan=False)
    anything = st.floats(allow_nan=allow_nan, allow_infinity=allow_infinity)
    parts = [mids, near, edges, edge_near, inside, anything]
    if isinstance(fmt, FixedFormat) and fmt.tie_window:
        # the edges of the tie window: (k + 1/2 +- w) / scale and the floats next to them
        w = Fraction(fmt.tie_window)

        def window_edge(t) -> float:
            code, side, steps = t
            return _next(float((Fraction(2 * code + 1, 2) + side * w) / fmt.scale), steps)
        parts.append(st.tuples(st.integers(fmt.lo - 1, fmt.hi), st.sampled_from((-1, 1)),
                               st.integers(-3, 3)).map(window_edge))
    s = st.one_of(*parts)

    def admissible(x: float) -> bool:
        if x != x:
            return allow_nan
        if math.isinf(x):
            return allow_infinity
        return True

    if width == 32:
        def to32(x: float) -> float:
            with np.errstate(over="ignore"):
                return float(np.float32(x))
        s = s.map(to32)
    return s.filter(admissible)
