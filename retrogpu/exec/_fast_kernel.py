"""The numba tile interpreter behind `retrogpu.exec.fast` (imported on first use: it loads numba).

One kernel, compiled once and cached on disk; the program arrives as data (see
`retrogpu.exec.fast.encode` for the layout). Semantics mirror `retrogpu.exec.reference`
operation for operation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..formats.kernels import quantize_inplace
from ..ir.ops import Op, SrcMod
from ..texture.fast import _face_coords, sample4, sample_tile
from .fast import (C_BIAS, C_NOQ, C_SHIFT, C_UNI, C_DST, C_END, C_FMT, C_KILL, C_MASK, C_NSRC, C_OP, C_PROJ, C_SAT, C_SMP, C_SRC,
                   C_ZMUL, F_ATZERO, F_BIAS, F_SCALE, MAX_BUNDLE, MODCODE, OPCODE, SRC_W)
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
# Ops MOV..DIVZ compute each channel from the same channel of their sources (_compute relies on it).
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
def _fetch(code, i, si, R, S, m, need):
    base = C_SRC + si * SRC_W
    slot = code[i, base]
    for c in range(4):
        if not (need >> c) & 1:
            continue
        sc = code[i, base + 1 + c]
        for t in range(m):
            S[si, c, t] = R[slot, sc, t]
    for mi in range(code[i, base + 5]):
        md = code[i, base + 6 + mi]
        for c in range(4):
            if not (need >> c) & 1:
                continue
            if md == M_NEG:
                for t in range(m):
                    S[si, c, t] = -S[si, c, t]
            elif md == M_ABS:
                for t in range(m):
                    S[si, c, t] = abs(S[si, c, t])
            elif md == M_BIAS:
                for t in range(m):
                    S[si, c, t] = S[si, c, t] - 0.5
            elif md == M_BX2:
                for t in range(m):
                    S[si, c, t] = 2.0 * S[si, c, t] - 1.0
            elif md == M_COMP:
                for t in range(m):
                    S[si, c, t] = 1.0 - S[si, c, t]
            elif md == M_X2:
                for t in range(m):
                    S[si, c, t] = 2.0 * S[si, c, t]
            elif md == M_UNSIGNED:
                for t in range(m):
                    x = S[si, c, t]
                    S[si, c, t] = x if x > 0.0 else 0.0
            else:
                for t in range(m):
                    S[si, c, t] = _sat(S[si, c, t])


@njit(cache=True)
def _texld(code, i, S, res, m, tdata, tmeta, toff, moff, srow, tsize, PC, lod, o4, wm):
    s = code[i, C_SMP]
    k = code[i, C_PROJ]
    for t in range(m):
        for c in range(4):
            PC[c, t] = S[0, c, t]
        if k > 0:
            q = S[0, k - 1, t]
            for c in range(k - 1):
                PC[c, t] = PC[c, t] / q
    data = tdata[toff[s]:toff[s + 1]]
    meta = tmeta[moff[s]:moff[s + 1]]
    row = srow[s]
    for t in range(m):
        lod[t] = 0.0
    if tsize[s, 2] != 0.0:
        w = tsize[s, 0]
        h = tsize[s, 1]
        cube = meta[0] == 1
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
    if code[i, C_BIAS] != 0:
        for t in range(m):
            lod[t] = lod[t] + S[0, 3, t]
    if wm == 15:
        sample_tile(data, meta, row, PC, lod, res, m)
    else:
        for t in range(m):
            r, g, b, a = sample4(data, meta, row, PC[0, t], PC[1, t], PC[2, t], lod[t])
            if wm & 1:
                res[0, t] = r
            if wm & 2:
                res[1, t] = g
            if wm & 4:
                res[2, t] = b
            if wm & 8:
                res[3, t] = a


@njit(cache=True)
def _compute(code, fpar, i, R, S, res, m, live, tdata, tmeta, toff, moff, srow, tsize, PC, lod, o4):
    # Only the written channels of res are computed (res may be the destination register itself:
    # other channels must stay untouched); per-channel ops fetch only those channels too.
    op = code[i, C_OP]
    zm = code[i, C_ZMUL] != 0
    wm = code[i, C_MASK] if code[i, C_DST] >= 0 else 15
    need = wm if op <= DIVZ else 15
    for si in range(code[i, C_NSRC]):
        _fetch(code, i, si, R, S, m, need)
    if op == MOV:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = S[0, c, t]
    elif op == ADD:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = S[0, c, t] + S[1, c, t]
    elif op == SUB:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = S[0, c, t] - S[1, c, t]
    elif op == MUL:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = _prod(S[0, c, t], S[1, c, t], zm)
    elif op == MAD:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = _prod(S[0, c, t], S[1, c, t], zm) + S[2, c, t]
    elif op == LRP:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                a = S[0, c, t]
                res[c, t] = _prod(a, S[1, c, t], zm) + _prod(1.0 - a, S[2, c, t], zm)
    elif op == MIN:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                a = S[0, c, t]
                b = S[1, c, t]
                res[c, t] = a if a < b else b
    elif op == MAX:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                a = S[0, c, t]
                b = S[1, c, t]
                res[c, t] = a if a > b else b
    elif op == SLT:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = 1.0 if S[0, c, t] < S[1, c, t] else 0.0
    elif op == SGE:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = 1.0 if S[0, c, t] >= S[1, c, t] else 0.0
    elif op == CMP:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = S[1, c, t] if S[0, c, t] >= 0.0 else S[2, c, t]
    elif op == CND:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = S[1, c, t] if S[0, c, t] > 0.5 else S[2, c, t]
    elif op == CNDGE:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = S[1, c, t] if S[0, c, t] >= 0.5 else S[2, c, t]
    elif op == FRC:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                a = S[0, c, t]
                res[c, t] = a - np.floor(a)
    elif op == ABS:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                res[c, t] = abs(S[0, c, t])
    elif op == DIVZ:
        for c in range(4):
            if not (need >> c) & 1:
                continue
            for t in range(m):
                b = S[1, c, t]
                res[c, t] = 1.0 if b == 0.0 else S[0, c, t] / b
    elif op == DP2ADD or op == DP3 or op == DP4:
        for t in range(m):
            d = _prod(S[0, 0, t], S[1, 0, t], zm) + _prod(S[0, 1, t], S[1, 1, t], zm)
            if op == DP2ADD:
                d = d + S[2, 0, t]
            else:
                d = d + _prod(S[0, 2, t], S[1, 2, t], zm)
                if op == DP4:
                    d = d + _prod(S[0, 3, t], S[1, 3, t], zm)
            for c in range(4):
                if (wm >> c) & 1:
                    res[c, t] = d
    elif op == RCP or op == RSQ or op == LOG or op == EXP or op == POW:
        z = fpar[i, F_ATZERO]
        for t in range(m):
            x = S[0, 0, t]
            if op == RCP:
                d = z if x == 0.0 else 1.0 / x
            elif op == RSQ:
                d = z if x == 0.0 else 1.0 / math.sqrt(abs(x))
            elif op == LOG:
                d = z if x == 0.0 else _log2(abs(x))
            elif op == EXP:
                d = 2.0 ** x
            else:
                d = abs(x) ** S[1, 0, t]
            for c in range(4):
                if (wm >> c) & 1:
                    res[c, t] = d
    elif op == NRM:
        z = fpar[i, F_ATZERO]
        for t in range(m):
            f = S[0, 0, t] * S[0, 0, t] + S[0, 1, t] * S[0, 1, t] + S[0, 2, t] * S[0, 2, t]
            k = 1.0 / math.sqrt(f) if f != 0.0 else z
            for c in range(4):
                if (wm >> c) & 1:
                    res[c, t] = S[0, c, t] * k
    elif op == SINCOS:
        ds = code[i, C_DST]
        for t in range(m):
            x = S[0, 0, t]
            if wm & 1:
                res[0, t] = _trig(x, False)
            if wm & 2:
                res[1, t] = _trig(x, True)
            if wm & 4:
                res[2, t] = R[ds, 2, t]
            if wm & 8:
                res[3, t] = R[ds, 3, t]
    elif op == CRS:
        ds = code[i, C_DST]
        for t in range(m):
            if wm & 1:
                res[0, t] = S[0, 1, t] * S[1, 2, t] - S[0, 2, t] * S[1, 1, t]
            if wm & 2:
                res[1, t] = S[0, 2, t] * S[1, 0, t] - S[0, 0, t] * S[1, 2, t]
            if wm & 4:
                res[2, t] = S[0, 0, t] * S[1, 1, t] - S[0, 1, t] * S[1, 0, t]
            if wm & 8:
                res[3, t] = R[ds, 3, t]
    elif op == TEXLD:
        _texld(code, i, S, res, m, tdata, tmeta, toff, moff, srow, tsize, PC, lod, o4, wm)
    elif op == TEXKILL:
        km = code[i, C_KILL]
        for t in range(m):
            for c in range(4):
                if (km >> c) & 1 and S[0, c, t] < 0.0:
                    live[t] = 0


@njit(cache=True)
def _dst(code, fpar, i, res, rows, m, exact):
    mask = code[i, C_MASK]
    bias = fpar[i, F_BIAS]
    scale = fpar[i, F_SCALE]
    shift = code[i, C_SHIFT]
    sat = code[i, C_SAT] != 0
    row = rows[code[i, C_FMT]]
    for c in range(4):
        if not (mask >> c) & 1:
            continue
        if bias != 0.0:
            for t in range(m):
                res[c, t] = res[c, t] + bias
        if shift != 0:
            for t in range(m):
                res[c, t] = res[c, t] * scale
        if sat:
            for t in range(m):
                res[c, t] = _sat(res[c, t])
        if not exact and code[i, C_NOQ] == 0:
            quantize_inplace(res[c, :m], row)


@njit(cache=True)
def _tile(code, fpar, rows, attrs, uni, n_attr, n_uni, n_slots, tdata, tmeta, toff, moff, srow, tsize,
          out_slots, depth_slot, exact, p0, m, R, S, ST, PC, lod, o4, live, stage_instr, out, alive, depth):
    for k in range(n_attr):
        for c in range(4):
            for t in range(m):
                R[k, c, t] = attrs[k, p0 + t, c]
    for k in range(n_uni):
        for c in range(4):
            v = uni[k, c]
            for t in range(m):
                R[n_attr + k, c, t] = v
    for k in range(n_attr + n_uni, n_slots):
        for c in range(4):
            for t in range(m):
                R[k, c, t] = 0.0
    for t in range(m):
        live[t] = 1
    nb = 0
    for i in range(code.shape[0]):
        ds = code[i, C_DST]
        # The only writer of its bundle, and the bundle's last instruction: its sources are
        # already fetched, so it writes the destination register directly (no staging copy).
        direct = ds >= 0 and nb == 0 and code[i, C_END] != 0
        res = R[ds] if direct else ST[nb]
        mi = 1 if code[i, C_UNI] != 0 else m
        _compute(code, fpar, i, R, S, res, mi, live, tdata, tmeta, toff, moff, srow, tsize, PC, lod, o4)
        if ds >= 0:
            _dst(code, fpar, i, res, rows, mi, exact)
            if mi == 1:
                mask = code[i, C_MASK]
                for c in range(4):
                    if (mask >> c) & 1:
                        v = res[c, 0]
                        for t in range(1, m):
                            res[c, t] = v
            if not direct:
                stage_instr[nb] = i
                nb += 1
        if code[i, C_END] != 0:
            for j in range(nb):
                ii = stage_instr[j]
                ds = code[ii, C_DST]
                mask = code[ii, C_MASK]
                for c in range(4):
                    if (mask >> c) & 1:
                        for t in range(m):
                            R[ds, c, t] = ST[j, c, t]
            nb = 0
    for o in range(out_slots.shape[0]):
        s = out_slots[o]
        for t in range(m):
            for c in range(4):
                out[o, p0 + t, c] = R[s, c, t]
    for t in range(m):
        alive[p0 + t] = live[t]
    if depth_slot >= 0:
        for t in range(m):
            depth[p0 + t] = R[depth_slot, 0, t]


@njit(cache=True, parallel=True)
def interpret(code, fpar, rows, attrs, uni, n_slots, n_attr, n_uni, tdata, tmeta, toff, moff, srow, tsize,
              out_slots, depth_slot, exact, tile, nthreads, out, alive, depth):
    """Run the encoded program over every pixel (see `retrogpu.exec.fast.encode`)."""
    n = alive.shape[0]
    ntiles = (n + tile - 1) // tile
    nchunks = max(1, min(ntiles, nthreads * 8))
    for ch in prange(nchunks):
        R = np.zeros((n_slots, 4, tile))
        S = np.zeros((3, 4, tile))
        ST = np.zeros((MAX_BUNDLE, 4, tile))
        PC = np.zeros((4, tile))
        lod = np.zeros(tile)
        o4 = np.zeros(4)
        live = np.ones(tile, dtype=np.uint8)
        stage_instr = np.zeros(MAX_BUNDLE, dtype=np.int64)
        t0 = ch * ntiles // nchunks
        t1 = (ch + 1) * ntiles // nchunks
        for ti in range(t0, t1):
            p0 = ti * tile
            m = min(tile, n - p0)
            _tile(code, fpar, rows, attrs, uni, n_attr, n_uni, n_slots, tdata, tmeta, toff, moff, srow, tsize,
                  out_slots, depth_slot, exact, p0, m, R, S, ST, PC, lod, o4, live, stage_instr, out, alive, depth)


_jitcache.guard(__file__, [_kernels.__file__, _kernels._base.__file__, _texfast.__file__,
                          _texfast._texel.__file__, _texfast._sampler.__file__, _fast.__file__], globals())
