"""Scenes for the techniques: the built-in CC0 map, or any ``.exr``/``.hdr`` file."""

from __future__ import annotations

import hashlib
import importlib.resources
from pathlib import Path

import numpy as np

from ..errors import Error

#: The built-in scene (CC0, Greg Zaal / HDRI Haven via Blender; see retrogpu/data/hdri/LICENSE.txt).
DEFAULT_SCENE = "studio.exr"


def default_scene_path() -> Path:
    """Path of the built-in scene shipped as package data."""
    p = importlib.resources.files("retrogpu") / "data" / "hdri" / DEFAULT_SCENE
    path = Path(str(p))
    if not path.is_file():
        raise Error(f"the built-in scene {path} is missing from this installation")
    return path


def load_scene(path=None) -> np.ndarray:
    """Read a lat-long radiance map as float32 H×W×3 (``None``: the built-in scene).

    Raises
    ------
    retrogpu.ImageFileError
        If the file cannot be read (raised by `retrogpu.io.read_image`).
    retrogpu.Error
        If the image is not RGB(A) or holds non-finite values. Negative values read as 0.
    """
    from .. import io as rio

    p = default_scene_path() if path is None else Path(path)
    img = rio.read_image(p)
    a = np.asarray(getattr(img, "values", img), dtype=np.float32)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] < 3:
        raise Error(f"{p}: a scene must be an RGB image, got shape {a.shape}")
    a = np.ascontiguousarray(a[:, :, :3])
    if not np.all(np.isfinite(a)):
        raise Error(f"{p}: the scene has non-finite values")
    # Lossy EXR compression (DWAB, as in the built-in map) leaves a few tiny negatives (3 texels
    # of about -3e-6 in studio.exr); radiance is non-negative, so they read as 0.
    return np.maximum(a, 0.0)


def parse_size(text: str) -> tuple[int, int]:
    """``"256x128"`` → (256, 128)."""
    try:
        w, h = text.lower().split("x")
        size = (int(w), int(h))
    except ValueError:
        raise Error(f"size must be WxH, e.g. 256x128, got {text!r}") from None
    if min(size) < 1 or max(size) > 8192:
        raise Error(f"size {text!r} is out of range (1..8192 per axis)")
    return size


def scene_at(scene, size) -> np.ndarray:
    """The scene resampled to the output size ``(width, height)``: float32 H×W×3.

    Every technique draws its first pass 1:1 from this image, and its ideal starts from the same
    values, so the comparison measures the technique, not the resampling. The resampling uses
    `retrogpu.texture`: a box-filtered FP32 mip chain when the sizes are power-of-two multiples
    (each output texel the exact mean of its k×k block), else bilinear filtering of the nearest
    larger level (addressing WRAP in u, the lat-long seam, and CLAMP in v).
    """
    a = np.asarray(scene, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] < 3:
        raise Error(f"a scene must be H×W×3, got shape {a.shape}")
    w, h = int(size[0]), int(size[1])
    # A technique's run and ideal (and every technique of a demo) ask for the same image: keep
    # the last few, keyed by the scene's contents.
    key = (hashlib.blake2b(np.ascontiguousarray(a[:, :, :3]).tobytes(), digest_size=16).digest(),
           a.shape, w, h)
    hit = _RESAMPLED.get(key)
    if hit is None:
        hit = _resample(a, w, h)
        hit.setflags(write=False)
        if len(_RESAMPLED) >= 4:
            _RESAMPLED.pop(next(iter(_RESAMPLED)))
        _RESAMPLED[key] = hit
    return hit.copy()


_RESAMPLED: dict = {}


def _resample(a, w, h):
    from ..texture import SamplerState, Texture, sample

    sh, sw = a.shape[:2]
    if (sw, sh) == (w, h):
        return np.ascontiguousarray(a[:, :, :3])
    rgba = np.concatenate([a[:, :, :3], np.ones((sh, sw, 1), np.float32)], axis=2)

    def pow2(n):
        return n > 0 and n & (n - 1) == 0

    if all(map(pow2, (sw, sh, w, h))) and sw // w == sh // h and sw >= w:
        tex = Texture.from_array(rgba, format="A32B32G32R32F", mips=True)
        level = int(np.log2(sw // w))
        return np.ascontiguousarray(tex.levels[level][:, :, :3].astype(np.float32))
    tex = Texture.from_array(rgba, format="A32B32G32R32F")
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    uu, vv = np.meshgrid(u, v)
    samp = SamplerState(filter="linear", address_u="wrap", address_v="clamp")
    out = sample(tex, samp, np.stack([uu.ravel(), vv.ravel()], axis=1))
    return np.ascontiguousarray(out[:, :3].reshape(h, w, 3).astype(np.float32))
