"""D3D9 alpha blending: ``BlendState(src=..., dst=..., op=...)`` and the blend equation.

Factors (D3DBLEND, D3D9 "D3DBLEND enumeration"; S = source colour, D = destination colour):

==============  ===========================================
ZERO            (0, 0, 0, 0)
ONE             (1, 1, 1, 1)
SRCCOLOR        (Rs, Gs, Bs, As)
INVSRCCOLOR     (1 − Rs, 1 − Gs, 1 − Bs, 1 − As)
SRCALPHA        (As, As, As, As)
INVSRCALPHA     (1 − As, ...)
DESTALPHA       (Ad, Ad, Ad, Ad)
INVDESTALPHA    (1 − Ad, ...)
DESTCOLOR       (Rd, Gd, Bd, Ad)
INVDESTCOLOR    (1 − Rd, 1 − Gd, 1 − Bd, 1 − Ad)
SRCALPHASAT     (f, f, f, 1), f = min(As, 1 − Ad)
BLENDFACTOR     the constant D3DRS_BLENDFACTOR
INVBLENDFACTOR  1 − the constant
==============  ===========================================

Operations (D3DBLENDOP): ADD S·Fs + D·Fd, SUBTRACT S·Fs − D·Fd, REVSUBTRACT D·Fd − S·Fs,
MIN min(S, D), MAX max(S, D) (MIN and MAX ignore the factors, per the D3D9 page).

Precision: the render target passes S, D and the constant already converted to its own format;
factors and the equation are then evaluated in float64 and the result is converted to the
target's format once (`retrogpu.pipeline.target`). For UNORM8/UNORM16 targets this equals the
exactly rounded blend of the stored codes (no exact ties exist: (a·b + c·d)/(2^n − 1) is never
k + ½). Unverified: real 8-bit blenders may round each product separately (D3D9 leaves it
unspecified).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DeviceError

__all__ = ["BlendState", "FACTORS", "OPS", "blend"]

FACTORS = ("ZERO", "ONE", "SRCCOLOR", "INVSRCCOLOR", "SRCALPHA", "INVSRCALPHA", "DESTALPHA",
           "INVDESTALPHA", "DESTCOLOR", "INVDESTCOLOR", "SRCALPHASAT", "BLENDFACTOR", "INVBLENDFACTOR")
OPS = ("ADD", "SUBTRACT", "REVSUBTRACT", "MIN", "MAX")


def _name(value, allowed, prefix, what):
    key = str(value).upper().replace("_", "")
    if key not in allowed and key.startswith("D3D" + prefix):
        key = key[len("D3D" + prefix):]
    if key not in allowed:
        raise DeviceError(f"unknown blend {what} {value!r}; use one of {allowed}")
    return key


@dataclass(frozen=True)
class BlendState:
    """D3D9 blend state (frozen, hashable).

    Parameters
    ----------
    src, dst : str
        D3DBLEND names (``"SRCALPHA"``, ``"D3DBLEND_INVSRCALPHA"``, case-insensitive).
    op : str
        D3DBLENDOP name.
    factor : tuple of 4 floats
        D3DRS_BLENDFACTOR (r, g, b, a) for BLENDFACTOR / INVBLENDFACTOR.
    src_alpha, dst_alpha, op_alpha : str or None
        D3DRS_SEPARATEALPHABLENDENABLE: the alpha channel's own factors and operation
        (None = the colour ones).
    """

    src: str = "ONE"
    dst: str = "ZERO"
    op: str = "ADD"
    factor: tuple = (1.0, 1.0, 1.0, 1.0)
    src_alpha: str | None = None
    dst_alpha: str | None = None
    op_alpha: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "src", _name(self.src, FACTORS, "BLEND", "factor"))
        object.__setattr__(self, "dst", _name(self.dst, FACTORS, "BLEND", "factor"))
        object.__setattr__(self, "op", _name(self.op, OPS, "BLENDOP", "operation"))
        for a, allowed, p, w in (("src_alpha", FACTORS, "BLEND", "factor"), ("dst_alpha", FACTORS, "BLEND", "factor"),
                                 ("op_alpha", OPS, "BLENDOP", "operation")):
            v = getattr(self, a)
            if v is not None:
                object.__setattr__(self, a, _name(v, allowed, p, w))
        f = tuple(float(x) for x in self.factor)
        if len(f) != 4:
            raise DeviceError(f"blend factor needs 4 components, got {self.factor!r}")
        object.__setattr__(self, "factor", f)


def _factor(name, s, d, k):
    """Factor array (..., 4) for D3DBLEND ``name``."""
    one = np.ones_like(s)
    if name == "ZERO":
        return np.zeros_like(s)
    if name == "ONE":
        return one
    if name == "SRCCOLOR":
        return s
    if name == "INVSRCCOLOR":
        return 1.0 - s
    if name == "SRCALPHA":
        return np.repeat(s[..., 3:4], 4, axis=-1)
    if name == "INVSRCALPHA":
        return np.repeat(1.0 - s[..., 3:4], 4, axis=-1)
    if name == "DESTALPHA":
        return np.repeat(d[..., 3:4], 4, axis=-1)
    if name == "INVDESTALPHA":
        return np.repeat(1.0 - d[..., 3:4], 4, axis=-1)
    if name == "DESTCOLOR":
        return d
    if name == "INVDESTCOLOR":
        return 1.0 - d
    if name == "SRCALPHASAT":
        f = np.minimum(s[..., 3:4], 1.0 - d[..., 3:4])
        out = np.repeat(f, 4, axis=-1)
        out[..., 3] = 1.0
        return out
    if name == "BLENDFACTOR":
        return np.broadcast_to(k, s.shape).copy()
    return np.broadcast_to(1.0 - k, s.shape).copy()  # INVBLENDFACTOR


def _apply(op, s, fs, d, fd):
    with np.errstate(invalid="ignore", over="ignore"):
        if op == "MIN":
            return np.minimum(s, d)
        if op == "MAX":
            return np.maximum(s, d)
        a = s * fs
        b = d * fd
        if op == "ADD":
            return a + b
        if op == "SUBTRACT":
            return a - b
        return b - a  # REVSUBTRACT


def blend(state: BlendState, s, d, k=None):
    """The blend equation on float64 RGBA arrays (..., 4) already in the target's format.

    ``k`` is the blend constant in the target's format (default ``state.factor``).
    """
    s = np.asarray(s, dtype=np.float64)
    d = np.asarray(d, dtype=np.float64)
    k = np.asarray(state.factor if k is None else k, dtype=np.float64)
    out = _apply(state.op, s, _factor(state.src, s, d, k), d, _factor(state.dst, s, d, k))
    if state.src_alpha is not None or state.dst_alpha is not None or state.op_alpha is not None:
        sa = state.src_alpha or state.src
        da = state.dst_alpha or state.dst
        oa = state.op_alpha or state.op
        alpha = _apply(oa, s, _factor(sa, s, d, k), d, _factor(da, s, d, k))
        out[..., 3] = alpha[..., 3]
    return out
