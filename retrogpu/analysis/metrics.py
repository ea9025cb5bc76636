"""Error of an emulated technique against its float64 ideal, in display-space 8-bit steps.

The display is an 8-bit framebuffer, so the best picture any 8-bit technique can show is the ideal
rounded to the nearest code. The error of a pixel channel is therefore measured as

    | 255·emulated − 255·UNORM8(ideal) |

in codes ("8-bit steps"): 0 means the emulation shows exactly the best 8-bit picture, 1 means one
code off. The rounding is ``retrogpu.formats.UNORM8.quantize`` (the same conversion an A8R8G8B8
render target applies).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import Error

#: Hardware: an A8R8G8B8 display has 2^8 - 1 steps between black and white.
DISPLAY_STEPS = 255.0


@dataclass(frozen=True)
class DisplayError:
    """Summary of per-channel display errors, in 8-bit steps."""

    mean: float
    p99: float
    max: float
    count: int

    def __str__(self) -> str:
        return f"mean {self.mean:.3f}, p99 {self.p99:.2f}, max {self.max:.2f} steps"


def _unorm8():
    from ..formats import UNORM8  # lazy: formats pulls in its kernels
    return UNORM8


def display_steps(emulated, ideal) -> np.ndarray:
    """Per-channel error in 8-bit steps (float64 array of the images' shape).

    Parameters
    ----------
    emulated, ideal : array_like
        Display values in [0, 1] of the same shape (H×W×3). ``ideal`` is rounded to the nearest
        8-bit code first (the best 8-bit picture); ``emulated`` is used as given.
    """
    e = np.asarray(emulated, dtype=np.float64)
    i = np.asarray(ideal, dtype=np.float64)
    if e.shape != i.shape:
        raise Error(f"emulated image has shape {e.shape}, ideal has {i.shape}")
    if not np.all(np.isfinite(i)):
        raise Error("the ideal image has non-finite values")
    best = _unorm8().quantize(np.clip(i, 0.0, 1.0))
    # Display images decoded to float32 hold k/255 to within 2^-24 relative (≤ 1.5e-5 steps):
    # round that noise away.
    return np.round(np.abs(e - best) * DISPLAY_STEPS, 4)


def summarize(steps) -> DisplayError:
    """Mean, 99th percentile and maximum of an array of step errors (NaN counts as +inf)."""
    s = np.asarray(steps, dtype=np.float64).ravel()
    if s.size == 0:
        raise Error("no pixels to measure")
    s = np.where(np.isnan(s), np.inf, s)
    return DisplayError(float(np.mean(s)), float(np.percentile(s, 99)), float(np.max(s)), int(s.size))


def display_error(emulated, ideal) -> DisplayError:
    """`summarize(display_steps(emulated, ideal))`: one image pair."""
    return summarize(display_steps(emulated, ideal))


def compare(result, ideal) -> DisplayError:
    """Error of a `TechniqueResult` against its ideal over every exposure both show."""
    common = [e for e in result.display if e in ideal.display]
    if not common:
        raise Error("the result and its ideal share no exposure")
    steps = [display_steps(result.display[e], ideal.display[e]) for e in common]
    return summarize(np.concatenate([s.ravel() for s in steps]))


def relative_error(emulated, ideal, floor=0.0) -> np.ndarray:
    """|emulated − ideal| / max(|ideal|, floor), per element (for HDR render-target contents)."""
    e = np.asarray(emulated, dtype=np.float64)
    i = np.asarray(ideal, dtype=np.float64)
    if e.shape != i.shape:
        raise Error(f"emulated array has shape {e.shape}, ideal has {i.shape}")
    den = np.maximum(np.abs(i), floor)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.abs(e - i) / den
    return np.where((den == 0) & (e == i), 0.0, r)
