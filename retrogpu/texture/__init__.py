"""Textures, mip chains, cube maps and sampling (point / bilinear, D3D9 address modes).

Public names: `Texture`, `SamplerState`, `sample` (numpy reference), `project`,
`lod_from_derivatives`, `quad_derivatives`; submodules `cube` (face table, solid angles, lat-long)
and `fast` (numba ``sample_packed``, imported on first use so that numba loads only when needed).
"""

from __future__ import annotations

import importlib

from . import cube
from .sampler import SamplerState, lod_from_derivatives, project, quad_derivatives, sample
from .texture import Texture

__all__ = ["Texture", "SamplerState", "sample", "project", "lod_from_derivatives",
           "quad_derivatives", "cube", "fast"]


def __getattr__(name):
    if name == "fast":
        mod = importlib.import_module(".fast", __name__)
        globals()["fast"] = mod
        return mod
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
