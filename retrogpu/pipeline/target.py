"""Render targets: storage in a texel format, conversion of writes, write masks and blending.

Formats: A8R8G8B8, X8R8G8B8, A16B16G16R16 (UNORM: NaN -> 0, clamp to [0, 1], then nearest-even
code, D3D10 data-conversion rules), R16F and A16B16G16R16F (FP16: nearest-even with overflow to
inf, or ``fp16_rounding="rtz"``: toward zero, clamp to ±65504), R32F and A32B32G32R32F (FP32,
nearest-even). Reading back (`RenderTarget.values`, DESTCOLOR / DESTALPHA) decodes with the D3D9
defaults for channels the format lacks (X8R8G8B8 alpha = 1, R16F g = b = a = 1).

Blending (`retrogpu.pipeline.blend`) happens at the target's precision: the source and the blend
constant are first converted to the target's format (so UNORM targets clamp the source to
[0, 1], the D3D9 rule for fixed-point targets), the destination is the stored value, and the
blend result is converted once more on the write. Pixels with ``alive=False`` and channels outside
the colour write mask keep their stored codes.
"""

from __future__ import annotations

import numpy as np

from ..errors import DeviceError, FormatError
from ..formats import texel as _texel
from .blend import BlendState, blend as _blend

__all__ = ["RenderTarget", "parse_write_mask"]

_RGBA = "rgba"
#: D3DCOLORWRITEENABLE bits.
_MASK_BITS = {"r": 1, "g": 2, "b": 4, "a": 8}


def parse_write_mask(mask) -> tuple:
    """Write mask -> tuple of 4 bools. Accepts "rgba" subsets (any order; "" = none), ``None``
    (all) or the D3DCOLORWRITEENABLE integer (R = 1, G = 2, B = 4, A = 8)."""
    if mask is None:
        return (True, True, True, True)
    if isinstance(mask, (int, np.integer)) and not isinstance(mask, bool):
        if not 0 <= int(mask) <= 15:
            raise DeviceError(f"colour write mask must be in 0..15, got {mask}")
        return tuple(bool(int(mask) & _MASK_BITS[c]) for c in _RGBA)
    if isinstance(mask, str):
        m = mask.lower()
        if any(c not in _RGBA for c in m):
            raise DeviceError(f"colour write mask {mask!r} may only contain r, g, b, a")
        return tuple(c in m for c in _RGBA)
    raise DeviceError(f"colour write mask must be a string like 'rgb' or an int, got {mask!r}")


class RenderTarget:
    """A render target of ``width x height`` pixels in ``format``.

    Parameters
    ----------
    width, height : int
    format : str
        One of `retrogpu.formats.texel.RT_FORMATS`.
    fp16_rounding : {"nearest", "rtz"}
        Conversion of writes to FP16 channels.

    Attributes
    ----------
    texels : ndarray (H, W, C)
        Stored codes (uint8 / uint16 / half and float bit patterns), channel order of the format.
    values : ndarray (H, W, 4) float32
        Decoded RGBA.
    """

    def __init__(self, width, height, format="A8R8G8B8", fp16_rounding="nearest"):
        try:
            self.format = _texel.resolve(format)
            self._comps = _texel.rt_components(self.format, fp16_rounding)
        except FormatError as exc:
            raise DeviceError(str(exc)) from None
        w, h = int(width), int(height)
        if w < 1 or h < 1:
            raise DeviceError(f"render target must be at least 1x1, got {width}x{height}")
        self.width, self.height = w, h
        self.fp16_rounding = fp16_rounding
        self._codes = np.zeros((h, w, len(self.format.channels)), dtype=self.format.code_dtype)
        # which RGBA channel each stored channel holds
        self._chan = tuple(_RGBA.index(c) for c in self.format.channels)

    # ------------------------------------------------------------------ views

    @property
    def texels(self) -> np.ndarray:
        return self._codes.copy()

    def _decoded(self) -> np.ndarray:
        out = np.empty((self.height, self.width, 4), dtype=np.float64)
        for j in range(4):
            out[..., j] = self.format.defaults[j]
        for i, (c, j) in enumerate(zip(self._comps, self._chan)):
            out[..., j] = np.asarray(c.decode(self._codes[..., i]), dtype=np.float64)
        return out

    @property
    def values(self) -> np.ndarray:
        return self._decoded().astype(np.float32)

    @property
    def values64(self) -> np.ndarray:
        """Decoded RGBA as float64 (exact)."""
        return self._decoded()

    # ------------------------------------------------------------------ conversion

    def _convert(self, rgba):
        """RGBA float64 (..., 4) -> codes of the stored channels (..., C)."""
        out = np.empty(rgba.shape[:-1] + (len(self._comps),), dtype=self.format.code_dtype)
        for i, (c, j) in enumerate(zip(self._comps, self._chan)):
            out[..., i] = np.asarray(c.encode(np.ascontiguousarray(rgba[..., j]))).astype(self.format.code_dtype)
        return out

    def _in_format(self, rgba):
        """RGBA converted to the target's precision and read back (missing channels use the colour
        channel's number format, so the blender sees e.g. an 8-bit source alpha on X8R8G8B8)."""
        out = np.empty(rgba.shape, dtype=np.float64)
        for j in range(4):
            c = self._comps[self._chan.index(j)] if j in self._chan else self._comps[0]
            out[..., j] = np.asarray(c.decode(c.encode(np.ascontiguousarray(rgba[..., j]))), dtype=np.float64)
        return out

    # ------------------------------------------------------------------ operations

    def clear(self, rgba=(0.0, 0.0, 0.0, 0.0)):
        """Fill every pixel with ``rgba`` converted to the format (no mask, no blend)."""
        c = np.asarray(rgba, dtype=np.float64).reshape(-1)
        if c.shape != (4,):
            raise DeviceError(f"clear colour needs 4 components, got {rgba!r}")
        self._codes[...] = self._convert(c[None, None, :])

    def write(self, rgba, alive=None, write_mask="rgba", blend=None):
        """Write shader output ``rgba`` (H x W x 4 floats) to the pixels where ``alive``.

        Parameters
        ----------
        rgba : array (H, W, 4)
        alive : bool array (H, W) or None
            False pixels (killed, outside the primitive) are untouched.
        write_mask : str, int or None
            D3DRS_COLORWRITEENABLE (see `parse_write_mask`).
        blend : BlendState or None
            None writes the converted source; otherwise the D3D9 blend equation is applied at
            the target's precision.
        """
        src = np.asarray(rgba, dtype=np.float64)
        if src.shape != (self.height, self.width, 4):
            raise DeviceError(f"write wants an array {self.height} x {self.width} x 4, got {np.shape(rgba)}")
        if alive is None:
            alive = np.ones((self.height, self.width), dtype=bool)
        alive = np.asarray(alive)
        if alive.shape != (self.height, self.width) or alive.dtype != bool:
            raise DeviceError(f"alive must be a bool array {self.height} x {self.width}, got "
                              f"{alive.dtype} {alive.shape}")
        mask = parse_write_mask(write_mask)
        if blend is not None:
            if not isinstance(blend, BlendState):
                raise DeviceError(f"blend must be a BlendState or None, got {type(blend).__name__}")
            s = self._in_format(src)
            d = self._decoded()
            k = self._in_format(np.asarray(blend.factor, dtype=np.float64)[None, None, :])[0, 0]
            src = _blend(blend, s, d, k)
        new = self._convert(src)
        for i, j in enumerate(self._chan):
            if mask[j]:
                ch = self._codes[..., i]
                ch[alive] = new[..., i][alive]

    def __repr__(self):
        return f"RenderTarget({self.width}x{self.height}, {self.format.name})"
