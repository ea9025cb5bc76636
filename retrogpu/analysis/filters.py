"""Float64 filter weights and image operations for the techniques' ideals.

Nothing here is used to draw a technique's pixels: the emulated passes go through
`retrogpu.Device`. These functions state what those passes approximate, exactly, in float64.
Fetches (`shift`, `bilinear`) use `retrogpu.texture`'s own sampler on float64 data (D3D9 texel
centres at (i + 0.5)/W, addressing CLAMP), so ideal and emulation share one sampling rule.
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


def _sample64(img, u, v, filter):
    """Sample a float64 H×W×C image (C ≤ 4) with `retrogpu.texture`'s sampler, in float64.

    The image is handed to `retrogpu.texture.sampler.sample_arrays` as the flat data of a one-level
    2-D texture (the layout of `Texture.packed`), so the ideal uses the emulator's own D3D9
    addressing and filter arithmetic, without any storage format in between.
    """
    from ..texture.sampler import SamplerState, sample_arrays

    a = np.asarray(img, dtype=np.float64)
    h, w = a.shape[:2]
    c = 1 if a.ndim == 2 else a.shape[2]
    if c > 4:
        raise Error(f"at most 4 channels can be sampled, got {c}")
    rgba = np.zeros((h, w, 4))
    rgba[:, :, :c] = a.reshape(h, w, c)
    meta = np.array([0, 1, 1, 0, 0, w, h], dtype=np.int64)
    row = SamplerState.make(address="clamp", filter=filter).row()
    u, v = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
    out = sample_arrays(rgba.reshape(-1), meta, row, np.stack([u.ravel(), v.ravel()], axis=1), 0.0)
    out = out[:, :c].reshape(u.shape + (c,))
    return out if a.ndim == 3 else out[..., 0]


def shift(img, dy: int, dx: int) -> np.ndarray:
    """out[y, x] = img[clamp(y + dy), clamp(x + dx)]: a point fetch at an integer texel offset."""
    a = np.asarray(img)
    h, w = a.shape[:2]
    u, v = pixel_centres(w, h)
    return _sample64(a, u + dx / w, v + dy / h, "point")


def bilinear(img, u, v) -> np.ndarray:
    """Bilinear fetch of a float64 H×W×C image at normalized (u, v), addressing CLAMP.

    ``u`` and ``v`` broadcast together; the result has their shape plus C.
    """
    return _sample64(img, u, v, "linear")


def pixel_centres(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) grids (H×W) of the pixel centres of a full-screen quad with texcoords 0..1."""
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    return np.meshgrid(u, v)
