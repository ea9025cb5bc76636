"""Exact number formats: the only place where rounding and conversion happen.

Every format is a frozen, hashable `FixedFormat` or `FloatFormat` registered by name in ``ALL``:

========== ==========================================================================
UNORM8     k/255                         UNORM16    k/65535
S9_NV      n/255, n in [-255, 255]       S9_NV_256  n/255, n in [-256, 255]
SNORM8_NV  n/128                         SNORM16_NV n/32768
SNORM8     max(n/127, -1) (D3D10)        FX12       n/1024, n in [-2048, 2047]
R200_FIXED n/256, 12-bit (Unverified)    FP16       IEEE binary16
FP24       s16e7 bias 63, FTZ, RNE       FP24_TRUNC the same, truncating
FP32       IEEE binary32                 FP32_FTZ   binary32, denormals flushed
BF16       bfloat16
========== ==========================================================================

``fmt.quantize(x)``, ``fmt.encode(x)``, ``fmt.decode(codes)``, ``fmt.ulp(x)``, ``fmt.kernel_row()``;
numba kernels for executors are in `retrogpu.formats.kernels` (imported on first use).
"""

from __future__ import annotations

import importlib

from ..errors import FormatError
from .base import NEAREST_EVEN, NEAREST_UP, TRUNCATE, Format
from .fixed import FixedFormat
from .floating import FloatFormat
from .registry import (ALL, BF16, FP16, FP24, FP24_TRUNC, FP32, FP32_FTZ, FX12, R200_FIXED, S9_NV, S9_NV_256,
                       SNORM8, SNORM8_NV, SNORM16_NV, UNORM8, UNORM16, by_name)

__all__ = [
    "Format", "FixedFormat", "FloatFormat", "FormatError", "ALL", "by_name",
    "NEAREST_EVEN", "NEAREST_UP", "TRUNCATE",
    "UNORM8", "UNORM16", "S9_NV", "S9_NV_256", "SNORM8_NV", "SNORM16_NV", "SNORM8", "FX12", "R200_FIXED",
    "FP16", "FP24", "FP24_TRUNC", "FP32", "FP32_FTZ", "BF16",
]

# Submodules loaded on first use (kernels needs numba; texel and profiles belong to other areas).
_SUBMODULES = ("kernels", "texel", "profiles", "cli")


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
