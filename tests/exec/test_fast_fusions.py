"""The numba executor's fused paths give the reference's bits: a TEXLD whose coordinates are an
FP32 add of uniform offsets (`exec.fast._fuse_offsets`), sampled in one pass when the sampler is a
plain point one and in two steps otherwise, with the texel rounding skipped when the texture's
values already fit. Offsets, texels and samplers are drawn with their edge cases."""

import numpy as np
from hypothesis import given, strategies as st

import retrogpu as rg
from retrogpu.exec import fast, reference
from retrogpu.exec.common import RunInputs
from retrogpu.formats.profiles import PROFILES
from retrogpu.ir.assign import assign_formats
from retrogpu.ir.program import File, Reg
from retrogpu.texture.sampler import SamplerState

EDGE = [0.0, -0.0, 0.5, -0.5, 1.0, 1e-30, -1e-30, 3.0e38, -3.0e38, np.inf, -np.inf, np.nan, 0.1, 1 / 3]


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _listing(taps):
    body = "".join(f"add r{k}.xy, t0, c{k}\n" for k in range(taps))
    body += "".join(f"texld r{k}, r{k}, s0\n" for k in range(taps))
    body += "mul r7, r0, c0.w\n" + "".join(f"mad r7, r{k}, c{k}.w, r7\n" for k in range(1, taps))
    return "ps_2_0\ndcl t0.xy\ndcl_2d s0\n" + body + "mov oC0, r7\n"


offsets = st.one_of(st.sampled_from(EDGE), st.floats(-2, 2, allow_nan=False, width=32))


@given(taps=st.integers(1, 7), consts=st.lists(st.tuples(offsets, offsets, offsets), min_size=7, max_size=7),
       fmt=st.sampled_from(["A32B32G32R32F", "A16B16G16R16F", "A8R8G8B8"]),
       filt=st.sampled_from(["point", "linear"]),
       address=st.sampled_from(["clamp", "wrap", "border", "mirror"]),
       profile=st.sampled_from(["refrast", "r300", "nv30"]), seed=st.integers(0, 2**16))
def test_offset_texld_matches_the_reference(taps, consts, fmt, filt, address, profile, seed):
    rng = np.random.default_rng(seed)
    img = rng.uniform(-2, 4, (8, 8, 4))
    img[0, 0, 0] = np.inf
    if fmt == "A8R8G8B8":
        img = np.clip(img, 0, 1)
    tex = rg.Texture.from_array(img.astype(np.float32), format=fmt)
    prog = assign_formats(rg.shader(_listing(taps)), PROFILES[profile], {0: tex})
    n = 3 * 1024 + 16                         # several tiles, the last one partial
    tc = np.c_[rng.uniform(-0.5, 1.5, (n, 2)), np.zeros((n, 1)), np.ones((n, 1))]
    tc[:8, 0] = [np.nan, np.inf, -np.inf, 1e30, -1e30, -0.0, 0.0, 1.0]
    constants = np.array([(u, v, 0.0, w) for u, v, w in consts])
    inputs = RunInputs(n=n, attributes={Reg(File.TEXCOORD, 0): tc}, constants=constants,
                       textures={0: tex},
                       samplers={0: SamplerState.make(filter=filt, address=address, border=(0.25, 0.5, 1.5, -1.0))})
    for exact in (False, True):
        r = reference.run(prog, inputs, exact=exact).outputs[0]
        f = fast.run(prog, inputs, exact=exact).outputs[0]
        # Which payload survives when two NaNs meet in one add is the compiler's operand order
        # (IEEE 754 leaves it open; x86 keeps the first operand's): NaN-ness must agree there.
        both_nan = np.isnan(r) & np.isnan(f)
        bad = np.nonzero((_bits(r) != _bits(f)) & ~both_nan)
        assert bad[0].size == 0, (exact, bad, r[bad], f[bad])


def test_the_fusions_fire_on_the_blur():
    # the benchmark's pattern really takes the fused paths (else the test above proves little)
    prog = assign_formats(rg.shader(_listing(7)), PROFILES["refrast"], {})
    tex = rg.Texture.from_array(np.zeros((4, 4, 4), dtype=np.float32), format="A32B32G32R32F")
    inputs = RunInputs(n=16, attributes={Reg(File.TEXCOORD, 0): np.zeros((16, 4))}, constants=np.ones((7, 4)),
                       textures={0: tex}, samplers={0: SamplerState.make(filter="point", address="clamp")})
    code = fast.encode(prog, inputs)["code"]
    from retrogpu.ir.ops import Op
    texld = code[:, fast.C_OP] == fast.OPCODE[Op.TEXLD]
    assert texld.sum() == 7 and (code[texld, fast.C_OFS] == 1).all()
    assert not (code[:, fast.C_OP] == fast.OPCODE[Op.ADD]).any()        # the adds were absorbed
    assert (code[texld, fast.C_NOQ] == 1).all()                         # FP32 texels: no rounding
