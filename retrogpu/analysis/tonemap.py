"""Float64 tone-mapping helpers shared by the techniques' ideals (and their constants' tests).

References
----------
E. Reinhard, M. Stark, P. Shirley, J. Ferwerda, "Photographic Tone Reproduction for Digital
Images", SIGGRAPH 2002: log-average luminance, key scaling, L/(1+L) and the burn-out form.
DirectX SDK HDRLighting: the adaptation step L += (Lavg − L)·(1 − rate^(fps·Δt)).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import Error


def luminance(rgb, weights) -> np.ndarray:
    """Y = rgb · weights over the last axis (float64)."""
    a = np.asarray(rgb, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if a.shape[-1] < 3 or w.shape != (3,):
        raise Error(f"need RGB (…, 3+) and 3 weights, got {a.shape} and {w.shape}")
    return a[..., :3] @ w


def log_average(lum, delta: float) -> float:
    """L̄w = exp(mean(ln(δ + Lw))) (Reinhard 2002, eq. 1)."""
    L = np.asarray(lum, dtype=np.float64)
    if L.size == 0:
        raise Error("log-average of an empty image")
    if delta < 0 or np.any(L + delta <= 0):
        raise Error("log-average needs δ + L > 0 everywhere")
    return float(np.exp(np.mean(np.log(delta + L))))


def reinhard(L, white=None) -> np.ndarray:
    """Ld = L/(1 + L), or with burn-out L(1 + L/Lwhite²)/(1 + L) (Reinhard 2002, eqs. 3-4)."""
    L = np.asarray(L, dtype=np.float64)
    if white is None:
        return L / (1.0 + L)
    return L * (1.0 + L / (float(white) ** 2)) / (1.0 + L)


def adaptation_step(adapted, average, dt: float, rate: float, fps: float):
    """One frame of the SDK's eye adaptation: L + (L̄ − L)·(1 − rate^(fps·Δt))."""
    return adapted + (average - adapted) * (1.0 - rate ** (fps * dt))


def adaptation_half_life(rate: float, fps: float) -> float:
    """Seconds until half of the gap is closed: ln ½ / (fps · ln rate)."""
    if not 0.0 < rate < 1.0 or fps <= 0:
        raise Error(f"adaptation needs 0 < rate < 1 and fps > 0, got {rate}, {fps}")
    return math.log(0.5) / (fps * math.log(rate))
