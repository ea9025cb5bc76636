"""Shared fixtures of the executor tests: small textures and random interpolants in quad order."""

import numpy as np
from retrogpu.exec.common import RunInputs
from retrogpu.ir.program import File, Reg


def make_textures(seed=0, size=8, cube=False):
    from retrogpu.texture import Texture
    rng = np.random.default_rng(seed)
    texs = {s: Texture.from_array(rng.random((size, size, 4)), format="A8R8G8B8") for s in range(4)}
    if cube:
        texs[4] = Texture.from_array(rng.random((6, size, size, 2)), format="G16R16", kind="cube")
    return texs


def make_inputs(n=16, seed=0, textures=None, samplers=None, constants=None, lo=-0.25, hi=1.25):
    rng = np.random.default_rng(seed)
    attrs = {}
    for k in range(8):
        attrs[Reg(File.TEXCOORD, k)] = np.c_[rng.uniform(lo, hi, (n, 3)), rng.uniform(0.5, 2.0, n)]
    for k in range(3):
        attrs[Reg(File.INPUT, k)] = rng.uniform(-0.1, 1.1, (n, 4))
    state = np.zeros((25, 4))
    state[:16] = rng.uniform(-1, 1, (16, 4)).astype(np.float32)
    return RunInputs(n=n, attributes=attrs, constants=np.zeros((32, 4)) if constants is None else constants,
                     state=state, textures=textures or {}, samplers=samplers or {}, projected={})
