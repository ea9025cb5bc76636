"""Shared helpers: run a lowered program through assign_formats + the reference executor."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np

from retrogpu.exec import reference
from retrogpu.exec.common import RunInputs
from retrogpu.ir.assign import assign_formats
from retrogpu.ir.program import File, Reg

N = 4   # one quad


def run(program, profile="nv20", out=None, v0=None, v1=None, fog=None, tex=None, tc=None, constants=None,
        state=None, textures=None, samplers=None):
    """Run ``program`` on one quad whose pixels all share the given inputs; returns pixel 0 output."""
    attrs = {}
    for reg, v in ((Reg(File.INPUT, 0), v0), (Reg(File.INPUT, 1), v1), (Reg(File.INPUT, 2), fog)):
        if v is not None:
            attrs[reg] = np.tile(np.asarray(v, dtype=np.float64), (N, 1))
    for i, v in (tc or {}).items():
        attrs[Reg(File.TEXCOORD, i)] = np.tile(np.asarray(v, dtype=np.float64), (N, 1))
    kw = {}
    if constants is not None:
        kw["constants"] = np.asarray(constants, dtype=np.float64)
    if state is not None:
        kw["state"] = state
    if out is not None:
        program = dataclasses.replace(program, outputs=(out,))
    a = assign_formats(program, profile, textures or {})
    r = reference.run(a, RunInputs(N, attributes=attrs, textures=textures or {}, samplers=samplers or {}, **kw))
    return r.outputs[0][0], r


def q9(x) -> Fraction:
    """The 9-bit combiner value n/255 nearest x, ties to even n (S9_NV rounds nearest-even),
    clamped to [-1, 1] (NV_register_combiners output clamp)."""
    x = max(Fraction(-1), min(Fraction(1), Fraction(x)))
    n = x * 255
    fl = n.numerator // n.denominator
    frac = n - fl
    if frac > Fraction(1, 2) or (frac == Fraction(1, 2) and fl % 2 == 1):
        fl += 1
    return Fraction(fl, 255)


def as_frac(x: float) -> Fraction:
    """An executor result as an exact fraction k/255 (asserts it is one)."""
    k = round(float(x) * 255)
    assert abs(float(x) * 255 - k) < 1e-9, f"{x!r} is not a multiple of 1/255"
    return Fraction(k, 255)
