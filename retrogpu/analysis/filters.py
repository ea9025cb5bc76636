"""Float64 filter weights and image operations for the techniques' ideals.

Nothing here is used to draw a technique's pixels: the emulated passes go through
`retrogpu.Device`. These functions state what those passes approximate, exactly, in float64.

Sampling convention (D3D9, spec pipeline-semantics §5.1-5.2): texel i of a W-texel axis has its
centre at u = (i + 0.5)/W; bilinear filtering at u mixes texels floor(uW − 0.5) and the next,
addressing CLAMP (clamp to edge).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from ..errors import Error


def binomial(taps: int) -> list[Fraction]:
    """Binomial weights C(n, k)/2^n for n = taps − 1, exact: 7 taps → (1, 6, 15, 20, 15, 6, 1)/64."""
    if taps < 1:
        raise Error("a filter needs at least one tap")
    n = taps - 1
    return [Fraction(math.comb(n, k), 2 ** n) for k in range(taps)]


def moments(weights, offsets) -> tuple[float, float, float]:
    """(sum, mean, variance) of a 1-D kernel: Σw, Σw·x/Σw, Σw·(x − mean)²/Σw."""
    w = [Fraction(x) if isinstance(x, (int, Fraction)) else x for x in weights]
    x = list(offsets)
    s = sum(w)
    m = sum(wi * xi for wi, xi in zip(w, x)) / s
    v = sum(wi * (xi - m) ** 2 for wi, xi in zip(w, x)) / s
    return s, m, v


def image_moments(img, axis: int) -> tuple[float, float, float]:
    """(sum, mean, variance) along ``axis`` (0 = y, 1 = x) of a non-negative 2-D image."""
    a = np.asarray(img, dtype=np.float64)
    if a.ndim != 2:
        raise Error(f"need a 2-D image, got shape {a.shape}")
    prof = a.sum(axis=1 - axis)
    x = np.arange(prof.size, dtype=np.float64)
    s = prof.sum()
    if s == 0:
        raise Error("the image is black: no moments")
    m = (prof * x).sum() / s
    return float(s), float(m), float((prof * (x - m) ** 2).sum() / s)


def gaussian(x, y, rho: float) -> float:
    """The SDK's GaussianDistribution: exp(−(x² + y²)/(2ρ²)) / √(2πρ²).

    Quirk: the normalization is the 1-D one (HDRLighting.cpp, GaussianDistribution), so a 2-D use
    sums to about 2πρ²/√(2πρ²) and callers normalize or rely on it (spec §4.1 items 6 and 8).
    """
    g = 1.0 / math.sqrt(2.0 * math.pi * rho * rho)
    return g * math.exp(-(x * x + y * y) / (2.0 * rho * rho))


def shift(img, dy: int, dx: int) -> np.ndarray:
    """out[y, x] = img[clamp(y + dy), clamp(x + dx)] (a point fetch at an integer texel offset)."""
    a = np.asarray(img)
    h, w = a.shape[:2]
    ys = np.clip(np.arange(h) + dy, 0, h - 1)
    xs = np.clip(np.arange(w) + dx, 0, w - 1)
    return a[ys][:, xs]


def bilinear(img, u, v) -> np.ndarray:
    """Bilinear fetch of a float64 H×W×C image at normalized (u, v), addressing CLAMP.

    ``u`` and ``v`` broadcast together; the result has their shape plus C.
    """
    a = np.asarray(img, dtype=np.float64)
    h, w = a.shape[:2]
    fu = np.asarray(u, dtype=np.float64) * w - 0.5
    fv = np.asarray(v, dtype=np.float64) * h - 0.5
    i0 = np.floor(fu)
    j0 = np.floor(fv)
    al = (fu - i0)[..., None]
    be = (fv - j0)[..., None]
    i0 = i0.astype(np.int64)
    j0 = j0.astype(np.int64)
    i1 = np.clip(i0 + 1, 0, w - 1)
    j1 = np.clip(j0 + 1, 0, h - 1)
    i0 = np.clip(i0, 0, w - 1)
    j0 = np.clip(j0, 0, h - 1)
    return ((1 - al) * (1 - be) * a[j0, i0] + al * (1 - be) * a[j0, i1]
            + (1 - al) * be * a[j1, i0] + al * be * a[j1, i1])


def pixel_centres(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) grids (H×W) of the pixel centres of a full-screen quad with texcoords 0..1."""
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    return np.meshgrid(u, v)
