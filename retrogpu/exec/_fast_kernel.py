"""The numba tile interpreter behind `retrogpu.exec.fast` (imported on first use: it loads numba).

One kernel, compiled once and cached on disk; the program arrives as data (see
`retrogpu.exec.fast.encode` for the layout). Semantics mirror `retrogpu.exec.reference`
operation for operation.

Layout of the per-thread register block ``R[slot, channel, pixel]``: the program's slots
(interpolants, uniforms, writable registers), then ``N_SCRATCH`` slots for fetched (modified or
aliased) sources, then the staged results of multi-writer bundles. Every operand is a
(slot, channel) pair, so an unmodified source is read in place through its swizzle.

Perf notes (numba 0.68, measured on the 2-core machine, ``bench/executor.py``):
- numba increfs the array arguments of every call; with two threads, arrays both threads pass
  (the program, the texture) bounce one cache line between the cores. Each thread therefore
  copies the small program arrays once, and only TEXLD passes the shared texture arrays.
- Loops are over one channel of one slot (1-D views) with the loop-invariant choices (zmul, the
  destination modifiers) taken outside, so LLVM vectorizes them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..formats.kernels import quantize_inplace, round_fp32
from ..ir.ops import Op, SrcMod
from ..texture.fast import _face_coords, sample_tile
from .fast import (C_BIAS, C_BSTART, C_DST, C_END, C_FMT, C_FUSE, C_HOIST, C_KILL, C_MASK, C_NOQ, C_NSRC, C_OP, C_PROJ,
                   C_RES, C_SAT, C_SHIFT, C_SMP, C_SRC, C_UNI, C_ZMUL, F_ATZERO, F_BIAS, F_SCALE, MODCODE,
                   N_SCRATCH, OPCODE, S_FETCH, SRC_W)
from .. import _jitcache
from ..formats import kernels as _kernels
from ..texture import fast as _texfast
from . import fast as _fast


# opcodes and modifier codes as compile-time constants
MOV, ADD, SUB, MUL, MAD, LRP = (OPCODE[o] for o in (Op.MOV, Op.ADD, Op.SUB, Op.MUL, Op.MAD, Op.LRP))
MIN, MAX, SLT, SGE, CMP, CND, CNDGE = (OPCODE[o] for o in (Op.MIN, Op.MAX, Op.SLT, Op.SGE, Op.CMP, Op.CND,
                                                          Op.CNDGE))
FRC, ABS, DIVZ, DP2ADD, DP3, DP4 = (OPCODE[o] for o in (Op.FRC, Op.ABS, Op.DIVZ, Op.DP2ADD, Op.DP3, Op.DP4))
RCP, RSQ, EXP, LOG, POW = (OPCODE[o] for o in (Op.RCP, Op.RSQ, Op.EXP, Op.LOG, Op.POW))
NRM, SINCOS, CRS, TEXLD, TEXKILL = (OPCODE[o] for o in (Op.NRM, Op.SINCOS, Op.CRS, Op.TEXLD, Op.TEXKILL))
# Ops MOV..DIVZ compute each channel from the same channel of their sources (_alu relies on it).
assert [o.name for o in list(Op)[:OPCODE[Op.DIVZ] + 1]] == [
    "MOV", "ADD", "SUB", "MUL", "MAD", "LRP", "MIN", "MAX", "SLT", "SGE", "CMP", "CND", "CNDGE", "FRC", "ABS", "DIVZ"]
M_NEG, M_ABS, M_BIAS, M_BX2, M_COMP, M_X2, M_UNSIGNED, M_SAT = (
    MODCODE[m] for m in (SrcMod.NEG, SrcMod.ABS, SrcMod.BIAS, SrcMod.BX2, SrcMod.COMP, SrcMod.X2,
                         SrcMod.UNSIGNED, SrcMod.SAT))


@njit(cache=True)
def _sat(x):
    if x > 0.0:
        return 1.0 if x > 1.0 else x
    return 0.0


@njit(cache=True)
def _zprod(a, b):
    # the product with the D3D9 rule 0 * anything = 0 (``zmul``)
    p = a * b
    return 0.0 if (p != p and (a == 0.0 or b == 0.0)) else p


@njit(cache=True)
def _prod(a, b, zmul):
    p = a * b
    if zmul and p != p and (a == 0.0 or b == 0.0):
        return 0.0
    return p


@njit(cache=True)
def _log2(x):
    if x != x or x < 0.0:
        return np.nan
    return math.log2(x)


@njit(cache=True)
def _trig(x, sine):
    if not math.isfinite(x):
        return np.nan
    return math.sin(x) if sine else math.cos(x)


@njit(cache=True)
def _operand(code, i, si, sc, c):
    """(slot, channel) that channel ``c`` of source ``si`` reads: the register through its
    swizzle, or the fetched copy in scratch slot ``sc + si``."""
    base = C_SRC + si * SRC_W
    if code[i, base + S_FETCH] != 0:
        return sc + si, c
    return code[i, base], code[i, base + 1 + c]


@njit(cache=True)
def _fetch(code, i, si, R, sc, m, need):
    """Source ``si`` through its swizzle and modifiers into scratch slot ``sc + si``."""
    base = C_SRC + si * SRC_W
    slot = code[i, base]
    S = R[sc + si]
    for c in range(4):
        if not (need >> c) & 1:
            continue
        src = R[slot, code[i, base + 1 + c]]
        dst = S[c]
        for t in range(m):
            dst[t] = src[t]
    for mi in range(code[i, base + 5]):
        md = code[i, base + 6 + mi]
        for c in range(4):
            if not (need >> c) & 1:
                continue
            x = S[c]
            if md == M_NEG:
                for t in range(m):
                    x[t] = -x[t]
            elif md == M_ABS:
                for t in range(m):
                    x[t] = abs(x[t])
            elif md == M_BIAS:
                for t in range(m):
                    x[t] = x[t] - 0.5
            elif md == M_BX2:
                for t in range(m):
                    x[t] = 2.0 * x[t] - 1.0
            elif md == M_COMP:
                for t in range(m):
                    x[t] = 1.0 - x[t]
            elif md == M_X2:
                for t in range(m):
                    x[t] = 2.0 * x[t]
            elif md == M_UNSIGNED:
                for t in range(m):
                    v = x[t]
                    x[t] = v if v > 0.0 else 0.0
            else:
                for t in range(m):
                    x[t] = _sat(x[t])


@njit(cache=True)
def _per_channel(op, zm, d, a, b, e, m):
    """One channel of the ops MOV..DIVZ: d[t] = op(a[t], b[t], e[t])."""
    if op == MOV:
        for t in range(m):
            d[t] = a[t]
    elif op == ADD:
        for t in range(m):
            d[t] = a[t] + b[t]
    elif op == SUB:
        for t in range(m):
            d[t] = a[t] - b[t]
    elif op == MUL:
        if zm:
            for t in range(m):
                d[t] = _zprod(a[t], b[t])
        else:
            for t in range(m):
                d[t] = a[t] * b[t]
    elif op == MAD:
        if zm:
            for t in range(m):
                d[t] = _zprod(a[t], b[t]) + e[t]
        else:
            for t in range(m):
                d[t] = a[t] * b[t] + e[t]
    elif op == LRP:
        if zm:
            for t in range(m):
                x = a[t]
                d[t] = _zprod(x, b[t]) + _zprod(1.0 - x, e[t])
        else:
            for t in range(m):
                x = a[t]
                d[t] = x * b[t] + (1.0 - x) * e[t]
    elif op == MIN:
        for t in range(m):
            x = a[t]
            y = b[t]
            d[t] = x if x < y else y
    elif op == MAX:
        for t in range(m):
            x = a[t]
            y = b[t]
            d[t] = x if x > y else y
    elif op == SLT:
        for t in range(m):
            d[t] = 1.0 if a[t] < b[t] else 0.0
    elif op == SGE:
        for t in range(m):
            d[t] = 1.0 if a[t] >= b[t] else 0.0
    elif op == CMP:
        for t in range(m):
            d[t] = b[t] if a[t] >= 0.0 else e[t]
    elif op == CND:
        for t in range(m):
            d[t] = b[t] if a[t] > 0.5 else e[t]
    elif op == CNDGE:
        for t in range(m):
            d[t] = b[t] if a[t] >= 0.5 else e[t]
    elif op == FRC:
        for t in range(m):
            x = a[t]
            d[t] = x - np.floor(x)
    elif op == ABS:
        for t in range(m):
            d[t] = abs(a[t])
    else:  # DIVZ
        for t in range(m):
            y = b[t]
            d[t] = 1.0 if y == 0.0 else a[t] / y


@njit(cache=True)
def _per_channel_fp32(op, zm, d, a, b, e, m):
    """MOV, ADD, SUB, MUL, MAD with the FP32 destination rounding in the same loop (one pass
    instead of two; `retrogpu.exec.fast` marks them ``C_FUSE``)."""
    if op == MOV:
        for t in range(m):
            d[t] = round_fp32(a[t])
    elif op == ADD:
        for t in range(m):
            d[t] = round_fp32(a[t] + b[t])
    elif op == SUB:
        for t in range(m):
            d[t] = round_fp32(a[t] - b[t])
    elif op == MUL:
        if zm:
            for t in range(m):
                d[t] = round_fp32(_zprod(a[t], b[t]))
        else:
            for t in range(m):
                d[t] = round_fp32(a[t] * b[t])
    else:  # MAD
        if zm:
            for t in range(m):
                d[t] = round_fp32(_zprod(a[t], b[t]) + e[t])
        else:
            for t in range(m):
                d[t] = round_fp32(a[t] * b[t] + e[t])


@njit(cache=True)
def _alu(code, fpar, i, R, sc, m, live, q32):
    """Every op but TEXLD: sources in place or fetched, the result into slot ``code[i, C_RES]``
    (written channels only: the result may be the destination register itself)."""
    op = code[i, C_OP]
    zm = code[i, C_ZMUL] != 0
    rs = code[i, C_RES]
    wm = code[i, C_MASK] if rs >= 0 else 15
    need = wm if op <= DIVZ else 15
    ns = code[i, C_NSRC]
    for si in range(ns):
        if code[i, C_SRC + si * SRC_W + S_FETCH] != 0:
            _fetch(code, i, si, R, sc, m, need)
    if op <= DIVZ:
        for c in range(4):
            if not (wm >> c) & 1:
                continue
            s0, c0 = _operand(code, i, 0, sc, c)
            a = R[s0, c0]
            b = a
            e = a
            if ns > 1:
                s1, c1 = _operand(code, i, 1, sc, c)
                b = R[s1, c1]
            if ns > 2:
                s2, c2 = _operand(code, i, 2, sc, c)
                e = R[s2, c2]
            if q32:
                _per_channel_fp32(op, zm, R[rs, c], a, b, e, m)
            else:
                _per_channel(op, zm, R[rs, c], a, b, e, m)
        return
    # the other ops read up to four channels of each source per pixel, before writing any
    sa0, ca0 = _operand(code, i, 0, sc, 0)
    sa1, ca1 = _operand(code, i, 0, sc, 1)
    sa2, ca2 = _operand(code, i, 0, sc, 2)
    sa3, ca3 = _operand(code, i, 0, sc, 3)
    a0 = R[sa0, ca0]
    a1 = R[sa1, ca1]
    a2 = R[sa2, ca2]
    a3 = R[sa3, ca3]
    b0 = a0
    b1 = a0
    b2 = a0
    b3 = a0
    if ns > 1:
        sb0, cb0 = _operand(code, i, 1, sc, 0)
        sb1, cb1 = _operand(code, i, 1, sc, 1)
        sb2, cb2 = _operand(code, i, 1, sc, 2)
        sb3, cb3 = _operand(code, i, 1, sc, 3)
        b0 = R[sb0, cb0]
        b1 = R[sb1, cb1]
        b2 = R[sb2, cb2]
        b3 = R[sb3, cb3]
    e0 = a0
    if ns > 2:
        se0, ce0 = _operand(code, i, 2, sc, 0)
        e0 = R[se0, ce0]
    if op == TEXKILL:
        km = code[i, C_KILL]
        for t in range(m):
            if ((km & 1 and a0[t] < 0.0) or (km & 2 and a1[t] < 0.0) or (km & 4 and a2[t] < 0.0)
                    or (km & 8 and a3[t] < 0.0)):
                live[t] = 0
        return
    res = R[rs]
    if op == DP2ADD or op == DP3 or op == DP4:
        for t in range(m):
            d = _prod(a0[t], b0[t], zm) + _prod(a1[t], b1[t], zm)
            if op == DP2ADD:
                d = d + e0[t]
            else:
                d = d + _prod(a2[t], b2[t], zm)
                if op == DP4:
                    d = d + _prod(a3[t], b3[t], zm)
            for c in range(4):
                if (wm >> c) & 1:
                    res[c, t] = d
    elif op == RCP or op == RSQ or op == LOG or op == EXP or op == POW:
        z = fpar[i, F_ATZERO]
        for t in range(m):
            x = a0[t]
            if op == RCP:
                d = z if x == 0.0 else 1.0 / x
            elif op == RSQ:
                d = z if x == 0.0 else 1.0 / math.sqrt(abs(x))
            elif op == LOG:
                d = z if x == 0.0 else _log2(abs(x))
            elif op == EXP:
                d = 2.0 ** x
            else:
                d = abs(x) ** b0[t]
            for c in range(4):
                if (wm >> c) & 1:
                    res[c, t] = d
    elif op == NRM:
        z = fpar[i, F_ATZERO]
        for t in range(m):
            x = a0[t]
            y = a1[t]
            w = a2[t]
            q = a3[t]
            f = x * x + y * y + w * w
            k = 1.0 / math.sqrt(f) if f != 0.0 else z
            if wm & 1:
                res[0, t] = x * k
            if wm & 2:
                res[1, t] = y * k
            if wm & 4:
                res[2, t] = w * k
            if wm & 8:
                res[3, t] = q * k
    elif op == SINCOS:
        ds = code[i, C_DST]
        for t in range(m):
            x = a0[t]
            oz = R[ds, 2, t]
            ow = R[ds, 3, t]
            if wm & 1:
                res[0, t] = _trig(x, False)
            if wm & 2:
                res[1, t] = _trig(x, True)
            if wm & 4:
                res[2, t] = oz
            if wm & 8:
                res[3, t] = ow
    elif op == CRS:
        ds = code[i, C_DST]
        for t in range(m):
            x0 = a0[t]
            x1 = a1[t]
            x2 = a2[t]
            y0 = b0[t]
            y1 = b1[t]
            y2 = b2[t]
            ow = R[ds, 3, t]
            if wm & 1:
                res[0, t] = x1 * y2 - x2 * y1
            if wm & 2:
                res[1, t] = x2 * y0 - x0 * y2
            if wm & 4:
                res[2, t] = x0 * y1 - x1 * y0
            if wm & 8:
                res[3, t] = ow


@njit(cache=True)
def _quad_lod(PC, lod, m, w, h, cube):
    """Mip level per pixel from the 2x2 quad's coarse differences (ddx = p1 - p0, ddy = p2 - p0)."""
    for q0 in range(0, m, 4):
        # corners 0, 1 (right), 2 (below) of the quad; scalars, no per-quad allocation
        if cube:
            f0, s0, t0 = _face_coords(PC[0, q0], PC[1, q0], PC[2, q0])
            f1, s1, t1 = _face_coords(PC[0, q0 + 1], PC[1, q0 + 1], PC[2, q0 + 1])
            f2, s2, t2 = _face_coords(PC[0, q0 + 2], PC[1, q0 + 2], PC[2, q0 + 2])
        else:
            s0, t0 = PC[0, q0], PC[1, q0]
            s1, t1 = PC[0, q0 + 1], PC[1, q0 + 1]
            s2, t2 = PC[0, q0 + 2], PC[1, q0 + 2]
        dx0 = (s1 - s0) * w
        dx1 = (t1 - t0) * h
        dy0 = (s2 - s0) * w
        dy1 = (t2 - t0) * h
        rx = math.sqrt(dx0 * dx0 + dx1 * dx1)
        ry = math.sqrt(dy0 * dy0 + dy1 * dy1)
        r = rx if (rx > ry or rx != rx) else ry
        if ry != ry:
            r = ry
        lv = math.log2(r) if r > 0.0 else (-np.inf if r == 0.0 else np.nan)
        for j in range(4):
            lod[q0 + j] = lv


@njit(cache=True)
def _texld(code, i, R, sc, m, tdata, tmeta, toff, moff, srow, tsize, lod, zlod):
    s = code[i, C_SMP]
    k = code[i, C_PROJ]
    rs = code[i, C_RES]
    wm = code[i, C_MASK]
    if code[i, C_SRC + S_FETCH] != 0:
        _fetch(code, i, 0, R, sc, m, 15)
        PC = R[sc]
        if k > 0:
            q = PC[k - 1]
            for c in range(k - 1):
                x = PC[c]
                for t in range(m):
                    x[t] = x[t] / q[t]
    else:
        PC = R[code[i, C_SRC]]
    data = tdata[toff[s]:toff[s + 1]]
    meta = tmeta[moff[s]:moff[s + 1]]
    row = srow[s]
    mipped = tsize[s, 2] != 0.0
    if mipped:
        _quad_lod(PC, lod, m, tsize[s, 0], tsize[s, 1], meta[0] == 1)
    if code[i, C_BIAS] != 0:
        if not mipped:
            for t in range(m):
                lod[t] = 0.0
        w = PC[3]
        for t in range(m):
            lod[t] = lod[t] + w[t]
    lv = lod if (mipped or code[i, C_BIAS] != 0) else zlod
    if wm == 15:
        sample_tile(data, meta, row, PC, lv, R[rs], m)
    else:
        tmp = R[sc + 1]
        sample_tile(data, meta, row, PC, lv, tmp, m)
        for c in range(4):
            if (wm >> c) & 1:
                d = R[rs, c]
                x = tmp[c]
                for t in range(m):
                    d[t] = x[t]


@njit(cache=True)
def _dst(code, fpar, i, R, rows, m, exact):
    """``+ bias``, ``* 2**shift``, saturate, then the rounding, on the written channels."""
    mask = code[i, C_MASK]
    bias = fpar[i, F_BIAS]
    scale = fpar[i, F_SCALE]
    shift = code[i, C_SHIFT]
    sat = code[i, C_SAT] != 0
    rs = code[i, C_RES]
    quant = not exact and code[i, C_NOQ] == 0
    row = rows[code[i, C_FMT]]
    for c in range(4):
        if not (mask >> c) & 1:
            continue
        v = R[rs, c, :m]
        if bias != 0.0:
            for t in range(m):
                v[t] = v[t] + bias
        if shift != 0:
            for t in range(m):
                v[t] = v[t] * scale
        if sat:
            for t in range(m):
                v[t] = _sat(v[t])
        if quant:
            quantize_inplace(v, row)


@njit(cache=True)
def _broadcast(code, i, R, width):
    # a uniform result, computed on pixel 0, to the whole tile
    rs = code[i, C_RES]
    mask = code[i, C_MASK]
    for c in range(4):
        if (mask >> c) & 1:
            x = R[rs, c]
            v = x[0]
            for t in range(1, width):
                x[t] = v


@njit(cache=True)
def _commit(code, i, R, m):
    # the end of bundle i: staged results into their registers, in bundle order
    for j in range(code[i, C_BSTART], i + 1):
        rs = code[j, C_RES]
        ds = code[j, C_DST]
        if ds < 0 or rs == ds or code[j, C_HOIST] != 0:
            continue
        mask = code[j, C_MASK]
        for c in range(4):
            if (mask >> c) & 1:
                d = R[ds, c]
                x = R[rs, c]
                for t in range(m):
                    d[t] = x[t]


@njit(cache=True)
def _chunk(code, fpar, rows, attrs, uni, n_slots, n_all, n_attr, n_uni, zslots, tdata, tmeta, toff, moff, srow,
           tsize, out_slots, depth_slot, exact, tile, t0, t1, out, alive, depth):
    """Tiles t0..t1-1 on one thread: hoisted instructions once, then every tile."""
    n = alive.shape[0]
    R = np.zeros((n_all, 4, tile))
    lod = np.zeros(tile)
    zlod = np.zeros(tile)
    live = np.ones(tile, dtype=np.uint8)
    sc = n_slots
    ni = code.shape[0]
    for k in range(n_uni):
        for c in range(4):
            v = uni[k, c]
            x = R[n_attr + k, c]
            for t in range(tile):
                x[t] = v
    for i in range(ni):
        if code[i, C_HOIST] != 0:
            _alu(code, fpar, i, R, sc, 1, live, False)
            _dst(code, fpar, i, R, rows, 1, exact)
            _broadcast(code, i, R, tile)
    for ti in range(t0, t1):
        p0 = ti * tile
        m = min(tile, n - p0)
        for k in range(n_attr):
            for c in range(4):
                x = R[k, c]
                for t in range(m):
                    x[t] = attrs[k, p0 + t, c]
        for z in range(zslots.shape[0]):
            for c in range(4):
                x = R[zslots[z], c]
                for t in range(m):
                    x[t] = 0.0
        for t in range(m):
            live[t] = 1
        for i in range(ni):
            if code[i, C_HOIST] == 0:
                op = code[i, C_OP]
                mi = 1 if code[i, C_UNI] != 0 else m
                fused = not exact and code[i, C_FUSE] != 0
                if op == TEXLD:
                    _texld(code, i, R, sc, m, tdata, tmeta, toff, moff, srow, tsize, lod, zlod)
                else:
                    _alu(code, fpar, i, R, sc, mi, live, fused)
                if code[i, C_DST] >= 0:
                    if not fused:
                        _dst(code, fpar, i, R, rows, mi, exact)
                    if mi == 1:
                        _broadcast(code, i, R, m)
            if code[i, C_END] != 0 and code[i, C_BSTART] != i:
                _commit(code, i, R, m)
        for o in range(out_slots.shape[0]):
            s = out_slots[o]
            for c in range(4):
                x = R[s, c]
                for t in range(m):
                    out[o, p0 + t, c] = x[t]
        for t in range(m):
            alive[p0 + t] = live[t]
        if depth_slot >= 0:
            x = R[depth_slot, 0]
            for t in range(m):
                depth[p0 + t] = x[t]


@njit(cache=True, parallel=True)
def interpret(code, fpar, rows, attrs, uni, n_slots, n_all, n_attr, n_uni, zslots, tdata, tmeta, toff, moff, srow,
              tsize, out_slots, depth_slot, exact, tile, nthreads, out, alive, depth):
    """Run the encoded program over every pixel (see `retrogpu.exec.fast.encode`)."""
    n = alive.shape[0]
    ntiles = (n + tile - 1) // tile
    nchunks = max(1, min(ntiles, nthreads * 4))
    for ch in prange(nchunks):
        t0 = ch * ntiles // nchunks
        t1 = (ch + 1) * ntiles // nchunks
        # per-thread copies of the small arrays (see the module docstring)
        _chunk(code.copy(), fpar.copy(), rows.copy(), attrs, uni.copy(), n_slots, n_all, n_attr, n_uni,
               zslots.copy(), tdata, tmeta.copy(), toff.copy(), moff.copy(), srow.copy(), tsize.copy(),
               out_slots.copy(), depth_slot, exact, tile, t0, t1, out, alive, depth)


_jitcache.guard(__file__, [_kernels.__file__, _kernels._base.__file__, _texfast.__file__,
                          _texfast._texel.__file__, _texfast._sampler.__file__, _fast.__file__], globals())
