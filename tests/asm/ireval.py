"""A tiny float64 evaluator of the lowered IR for one pixel, written from the op table's formulas
(retrogpu/ir/ops.py) for the front-end tests only: no rounding, no formats. Texture loads return
``sampler(index, coords, attrs)`` from the test."""

from __future__ import annotations

import numpy as np

from retrogpu.ir.ops import Op, SrcMod
from retrogpu.ir.program import File, Reg

_MOD = {
    SrcMod.NEG: lambda x: -x, SrcMod.ABS: np.abs, SrcMod.BIAS: lambda x: x - 0.5,
    SrcMod.BX2: lambda x: 2 * x - 1, SrcMod.COMP: lambda x: 1 - x, SrcMod.X2: lambda x: 2 * x,
    SrcMod.UNSIGNED: lambda x: np.maximum(x, 0), SrcMod.SAT: lambda x: np.clip(x, 0, 1),
}


def run(program, regs, sampler=None):
    """Execute ``program``; ``regs`` maps Reg -> 4 floats (inputs); returns (regs, killed)."""
    state = {k: np.array(v, dtype=np.float64) for k, v in regs.items()}
    for i, lit in enumerate(program.literals):
        state[Reg(File.LITERAL, i)] = np.array(lit, dtype=np.float64)
    for idx, v in program.constants:
        state[Reg(File.CONST, idx)] = np.array(v, dtype=np.float64)
    killed = False
    for bundle in program.bundles:
        results = []
        for ins in bundle:
            srcs = []
            for s in ins.srcs:
                x = state.get(s.reg, np.full(4, np.nan))[["xyzw".index(c) for c in s.swizzle]]
                for m in s.mods:
                    x = _MOD[m](x)
                srcs.append(x)
            op = ins.op
            a = srcs[0]
            b = srcs[1] if len(srcs) > 1 else None
            c = srcs[2] if len(srcs) > 2 else None
            if op is Op.TEXKILL:
                comps = ins.attr("comps")
                killed |= any(a["xyzw".index(ch)] < 0 for ch in comps)
                continue
            d = {
                Op.MOV: lambda: a, Op.ADD: lambda: a + b, Op.SUB: lambda: a - b,
                Op.MUL: lambda: a * b, Op.MAD: lambda: a * b + c,
                Op.LRP: lambda: a * b + (1 - a) * c, Op.MIN: lambda: np.minimum(a, b),
                Op.MAX: lambda: np.maximum(a, b), Op.CMP: lambda: np.where(a >= 0, b, c),
                Op.CND: lambda: np.where(a > 0.5, b, c), Op.FRC: lambda: a - np.floor(a),
                Op.ABS: lambda: np.abs(a),
                Op.DIVZ: lambda: np.where(b == 0, 1.0, a / np.where(b == 0, 1.0, b)),
                Op.DP2ADD: lambda: np.full(4, a[0] * b[0] + a[1] * b[1] + c[0]),
                Op.DP3: lambda: np.full(4, a[:3] @ b[:3]), Op.DP4: lambda: np.full(4, a @ b),
                Op.RCP: lambda: np.full(4, 1 / a[0]), Op.RSQ: lambda: np.full(4, 1 / np.sqrt(abs(a[0]))),
                Op.EXP: lambda: np.full(4, 2 ** a[0]), Op.LOG: lambda: np.full(4, np.log2(abs(a[0]))),
                Op.POW: lambda: np.full(4, abs(a[0]) ** b[0]),
                Op.NRM: lambda: a / np.sqrt(a[:3] @ a[:3]),
                Op.SINCOS: lambda: np.array([np.cos(a[0]), np.sin(a[0]), 0, 0]),
                Op.CRS: lambda: np.append(np.cross(a[:3], b[:3]), 0.0),
                Op.TEXLD: lambda: np.array(sampler(ins.attr("sampler"), a, dict(ins.attrs)), float),
            }[op]()
            dst = ins.dst
            d = (d + dst.bias) * 2.0 ** dst.shift
            if dst.sat:
                d = np.clip(d, 0, 1)
            results.append((dst, d))
        for dst, d in results:
            cur = state.get(dst.reg, np.full(4, np.nan)).copy()
            for ch in dst.mask:
                cur["xyzw".index(ch)] = d["xyzw".index(ch)]
            state[dst.reg] = cur
    return state, killed


def coords_sampler(index, coords, attrs):
    """A 'texture' that returns its coordinates (so tests can see where a load looked)."""
    return coords
