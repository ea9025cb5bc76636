"""Nine-coefficient spherical-harmonic irradiance (Ramamoorthi & Hanrahan 2001), in float64.

Shared by the techniques that light with an environment (IBL) and by their ideals.

References
----------
R. Ramamoorthi, P. Hanrahan, "An Efficient Representation for Irradiance Environment Maps",
SIGGRAPH 2001, pp. 497-500: the real SH basis to l = 2, the clamped-cosine factors
Â0 = π, Â1 = 2π/3, Â2 = π/4, and the quadratic form of E(n) with c1..c5 (equation 13).

Coefficient order everywhere: L00, L1-1, L10, L11, L2-2, L2-1, L20, L21, L22 (y, z, x for l = 1).
Directions are (x, y, z) with z the "up" of the lat-long map (θ measured from +z).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import Error

# Basis normalizations, derived: Y_lm = K_lm · (polynomial). Evidence: spec §8, 0.282095 etc.
Y00 = 0.5 * math.sqrt(1.0 / math.pi)                 # 0.282095
Y1 = math.sqrt(3.0 / (4.0 * math.pi))                # 0.488603
Y2_XY = 0.5 * math.sqrt(15.0 / math.pi)              # 1.092548  (xy, yz, xz)
Y20 = 0.25 * math.sqrt(5.0 / math.pi)                # 0.315392  (3z^2 - 1)
Y22 = 0.25 * math.sqrt(15.0 / math.pi)               # 0.546274  (x^2 - y^2)

# Clamped-cosine convolution factors per band (Ramamoorthi & Hanrahan eq. 8).
A_HAT = (math.pi, 2.0 * math.pi / 3.0, math.pi / 4.0)

# The constants of the paper's quadratic form, re-derived (spec §8: 0.429043, 0.511664, 0.743125,
# 0.886227, 0.247708).
C1 = A_HAT[2] * Y22
C2 = A_HAT[1] * Y1 / 2.0
C3 = 3.0 * A_HAT[2] * Y20
C4 = A_HAT[0] * Y00
C5 = A_HAT[2] * Y20

BAND = (0, 1, 1, 1, 2, 2, 2, 2, 2)  # l of each coefficient


def _dirs(directions) -> np.ndarray:
    d = np.asarray(directions, dtype=np.float64)
    if d.shape[-1] != 3:
        raise Error(f"directions must have 3 components, got shape {d.shape}")
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    if np.any(n == 0):
        raise Error("a direction has zero length")
    return d / n


def basis(directions) -> np.ndarray:
    """The nine real SH basis functions at unit directions: (..., 9) float64."""
    d = _dirs(directions)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([
        np.full_like(x, Y00),
        Y1 * y, Y1 * z, Y1 * x,
        Y2_XY * x * y, Y2_XY * y * z, Y20 * (3.0 * z * z - 1.0), Y2_XY * x * z, Y22 * (x * x - y * y),
    ], axis=-1)


def project(radiance, directions, solid_angles) -> np.ndarray:
    """L_lm = Σ L(ω)·Y_lm(ω)·Δω over samples: (9, C) float64.

    Parameters
    ----------
    radiance : (N, C) array
        Radiance per sample (C channels, e.g. RGB).
    directions : (N, 3) array
        Sample directions (normalized here).
    solid_angles : (N,) array
        Δω of each sample (steradians); use ``latlong_solid_angles`` or the cube-map texel solid
        angles of ``retrogpu.texture``.
    """
    L = np.asarray(radiance, dtype=np.float64)
    if L.ndim == 1:
        L = L[:, None]
    w = np.asarray(solid_angles, dtype=np.float64).reshape(-1)
    Y = basis(directions).reshape(-1, 9)
    if not (L.shape[0] == Y.shape[0] == w.shape[0]):
        raise Error(f"{L.shape[0]} radiance samples, {Y.shape[0]} directions, {w.shape[0]} solid angles")
    return Y.T @ (L * w[:, None])


def irradiance(coeffs, normals) -> np.ndarray:
    """E(n) from nine coefficients by the paper's quadratic form (eq. 13): (..., C) float64."""
    L = np.asarray(coeffs, dtype=np.float64)
    if L.ndim == 1:
        L = L[:, None]
    if L.shape[0] != 9:
        raise Error(f"need 9 SH coefficients, got {L.shape[0]}")
    n = _dirs(normals)
    x, y, z = (n[..., k][..., None] for k in range(3))
    return (C1 * L[8] * (x * x - y * y) + C3 * L[6] * z * z + C4 * L[0] - C5 * L[6]
            + 2.0 * C1 * (L[4] * x * y + L[7] * x * z + L[5] * y * z)
            + 2.0 * C2 * (L[3] * x + L[1] * y + L[2] * z))


def irradiance_by_bands(coeffs, normals) -> np.ndarray:
    """E(n) = Σ Â_l L_lm Y_lm(n): the same value as `irradiance`, computed from the bands."""
    L = np.asarray(coeffs, dtype=np.float64)
    if L.ndim == 1:
        L = L[:, None]
    a = np.array([A_HAT[b] for b in BAND])
    return basis(normals) @ (a[:, None] * L)


def latlong_directions(height: int, width: int) -> np.ndarray:
    """Unit directions of the texel centres of a lat-long map: (H, W, 3); row 0 is θ ≈ 0 (+z)."""
    theta = (np.arange(height) + 0.5) * math.pi / height
    phi = (np.arange(width) + 0.5) * 2.0 * math.pi / width
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    return np.stack(np.broadcast_arrays(st * np.cos(phi)[None, :], st * np.sin(phi)[None, :], ct), axis=-1)


def latlong_solid_angles(height: int, width: int) -> np.ndarray:
    """Exact solid angle of each lat-long texel: (2π/W)·(cos θ0 − cos θ1), shape (H, W); sums to 4π."""
    edges = np.arange(height + 1) * math.pi / height
    band = (np.cos(edges[:-1]) - np.cos(edges[1:])) * 2.0 * math.pi / width
    return np.repeat(band[:, None], width, axis=1)


def project_latlong(scene) -> np.ndarray:
    """SH9 coefficients (9, C) of a lat-long radiance map (H×W×C)."""
    s = np.asarray(scene, dtype=np.float64)
    if s.ndim != 3:
        raise Error(f"a lat-long map must be H×W×C, got shape {s.shape}")
    h, w, c = s.shape
    return project(s.reshape(-1, c), latlong_directions(h, w).reshape(-1, 3),
                   latlong_solid_angles(h, w).reshape(-1))
