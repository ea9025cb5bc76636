"""Numba sampling: `sample_packed` returns exactly the float64 values of `retrogpu.texture.sample`.

Data layout: ``data, meta = texture.packed()`` and ``row = sampler.row()`` (see
`retrogpu.texture.Texture.packed` and `retrogpu.texture.sampler.ROW`). Every kernel here is
``cache=True`` and compiled once; the texture and the sampler are data. Each operation mirrors the
numpy reference in `retrogpu.texture.sampler` one for one (same float64 operations in the same
order, no fastmath), which the tests check bit for bit.

``sample_one(data, meta, row, c0, c1, c2, lod, out4)`` is callable from other njit code (the
fast executor) for one pixel.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..formats.texel import COORD_LIMIT
from .sampler import ROW

__all__ = ["sample_packed", "sample_one", "project_inplace"]

_LIM = COORD_LIMIT
_FILTER, _MIP, _AU, _AV = ROW.FILTER, ROW.MIP, ROW.AU, ROW.AV
_BR, _BIAS, _WBITS, _WROUND = ROW.BR, ROW.BIAS, ROW.WBITS, ROW.WROUND


@njit(cache=True, inline="always")
def _address(i, n, mode):
    # returns (index, border?)
    if mode == 1:  # wrap
        return i % n, False
    if mode == 2:  # mirror
        m = i % (2 * n)
        if m < n:
            return m, False
        return 2 * n - 1 - m, False
    if mode == 3:  # clamp
        return min(max(i, 0), n - 1), False
    if mode == 4:  # border
        out = i < 0 or i >= n
        return min(max(i, 0), n - 1), out
    j = -1 - i if i < 0 else i  # mirroronce
    return min(max(j, 0), n - 1), False


@njit(cache=True, inline="always")
def _sanitize(u):
    if np.isnan(u):
        return 0.0
    if u < -_LIM:
        return -_LIM
    if u > _LIM:
        return _LIM
    return u


@njit(cache=True, inline="always")
def _tap(off, w, h, i, j, au, av):
    # flat texel index of tap (i, j) after the address modes, or -1 for the border colour
    ii, bi = _address(i, w, au)
    jj, bj = _address(j, h, av)
    if bi or bj:
        return -1
    return off + jj * w + ii


@njit(cache=True, inline="always")
def _get(data, row, idx, k):
    if idx < 0:
        return row[_BR + k]
    return data[idx * 4 + k]


@njit(cache=True, inline="always")
def _lerp(p, q, w):
    if w == 0.0:
        return p
    return p + w * (q - p)


@njit(cache=True)
def _level_sample(data, meta, row, face, lvl, s, t, res):
    nl = meta[2]
    base = 4 + 3 * (face * nl + lvl)
    off = meta[base]
    w = meta[base + 1]
    h = meta[base + 2]
    u = _sanitize(s * w)
    v = _sanitize(t * h)
    au = int(row[_AU])
    av = int(row[_AV])
    if int(row[_FILTER]) == 1:
        idx = _tap(off, w, h, int(np.floor(u)), int(np.floor(v)), au, av)
        for k in range(4):
            res[k] = _get(data, row, idx, k)
        return
    x = u - 0.5
    y = v - 0.5
    fx = np.floor(x)
    fy = np.floor(y)
    a = x - fx
    b = y - fy
    i0 = int(fx)
    j0 = int(fy)
    wb = row[_WBITS]
    if wb >= 0:
        scale = 2.0 ** wb
        half = row[_WROUND]
        a = np.floor(a * scale + half) / scale
        b = np.floor(b * scale + half) / scale
        if a >= 1.0:
            i0 += 1
            a = 0.0
        if b >= 1.0:
            j0 += 1
            b = 0.0
    x00 = _tap(off, w, h, i0, j0, au, av)
    x10 = _tap(off, w, h, i0 + 1, j0, au, av)
    x01 = _tap(off, w, h, i0, j0 + 1, au, av)
    x11 = _tap(off, w, h, i0 + 1, j0 + 1, au, av)
    for k in range(4):
        t00 = _get(data, row, x00, k)
        t10 = _get(data, row, x10, k)
        t01 = _get(data, row, x01, k)
        t11 = _get(data, row, x11, k)
        top = _lerp(t00, t10, a)
        bot = _lerp(t01, t11, a)
        res[k] = _lerp(top, bot, b)


@njit(cache=True)
def _face_coords(x, y, z):
    ax = abs(x)
    ay = abs(y)
    az = abs(z)
    if ax >= ay and ax >= az:
        face = 0 if x >= 0 else 1
        sc = -z if face == 0 else z
        tc = -y
        ma = ax
    elif ay >= az:
        face = 2 if y >= 0 else 3
        sc = x
        tc = z if face == 2 else -z
        ma = ay
    else:
        face = 4 if z >= 0 else 5
        sc = x if face == 4 else -x
        tc = -y
        ma = az
    if np.isnan(ma):
        return face, np.nan, np.nan
    if ma > 0:
        return face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0)
    return face, 0.5, 0.5


@njit(cache=True)
def sample_one(data, meta, row, c0, c1, c2, lod, out4):
    """Sample one pixel into out4[0:4] (float64)."""
    if meta[0] == 1:
        face, s, t = _face_coords(c0, c1, c2)
    else:
        face = 0
        s = c0
        t = c1
    nl = meta[2]
    lam = lod + row[_BIAS]
    if np.isnan(lam):
        lam = 0.0
    mip = int(row[_MIP])
    if mip == 0 or nl == 1:
        _level_sample(data, meta, row, face, 0, s, t, out4)
    elif mip == 1:
        lv = np.floor(lam + 0.5)
        lv = min(max(lv, 0.0), float(nl - 1))
        _level_sample(data, meta, row, face, int(lv), s, t, out4)
    else:
        lc = min(max(lam, 0.0), float(nl - 1))
        fl = np.floor(lc)
        frac = lc - fl
        l0 = int(fl)
        _level_sample(data, meta, row, face, l0, s, t, out4)
        if frac != 0.0:
            tmp = np.empty(4, dtype=np.float64)
            _level_sample(data, meta, row, face, min(l0 + 1, nl - 1), s, t, tmp)
            for k in range(4):
                out4[k] = _lerp(out4[k], tmp[k], frac)
    if meta[3] != 0:
        out4[2] = np.sqrt(max(0.0, 1.0 - out4[0] * out4[0] - out4[1] * out4[1]))


@njit(cache=True)
def sample_packed(data, meta, sampler_row, coords, lod, out):
    """Sample N pixels: coords (N, 2|3) float64, lod (N,) float64, out (N, 4) float64."""
    n = coords.shape[0]
    nc = coords.shape[1]
    o4 = np.empty(4, dtype=np.float64)
    for p in range(n):
        c2 = coords[p, 2] if nc > 2 else 0.0
        sample_one(data, meta, sampler_row, coords[p, 0], coords[p, 1], c2, lod[p], o4)
        for k in range(4):
            out[p, k] = o4[k]


@njit(cache=True)
def project_inplace(coords, q, out):
    """out[p, k] = coords[p, k] / q[p] (texldp), float64."""
    for p in range(coords.shape[0]):
        for k in range(coords.shape[1]):
            out[p, k] = coords[p, k] / q[p]
