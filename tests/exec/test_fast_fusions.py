"""The numba executor's fused paths give the reference's bits: a TEXLD whose coordinates are an
FP32 add of uniform offsets (`exec.fast._fuse_offsets`), sampled in one pass when the sampler is a
plain point one and in two steps otherwise, with the texel rounding skipped when the texture's
values already fit. Offsets, texels and samplers are drawn with their edge cases."""

import numpy as np
import pytest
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


# -- shared index parts: offset TEXLDs on one sampler and one coordinate share the row (or column)
# part of the point texel index when their offsets on that axis are equal (`fast._share_parts`)

SHARE_OFFSETS = [0.0, -0.0, 0.125, -0.25, 1 / 3, np.nan, np.inf]


def _shared_listing(taps):
    # taps: (texcoord, sampler) per tap; c7 scales the computed offset of the last tap
    body = "".join(f"add r{k}.xy, t{tc}, c{k}\n" for k, (tc, _) in enumerate(taps[:-1]))
    tc, _ = taps[-1]
    k = len(taps) - 1
    body += f"mul r11, c{k}, c7\nadd r{k}.xy, t{tc}, r11\n"        # an offset known only at run time
    body += "".join(f"texld r{k}, r{k}, s{smp}\n" for k, (_, smp) in enumerate(taps))
    body += "mov r8, r0\n" + "".join(f"mad r8, r{k}, c{k}.w, r8\n" for k in range(1, len(taps)))
    return "ps_2_0\ndcl t0.xy\ndcl t1.xy\ndcl_2d s0\ndcl_2d s1\n" + body + "mov oC0, r8\n"


@given(taps=st.lists(st.tuples(st.integers(0, 1), st.integers(0, 1)), min_size=2, max_size=7),
       offs=st.lists(st.tuples(st.sampled_from(SHARE_OFFSETS), st.sampled_from(SHARE_OFFSETS)), min_size=8,
                     max_size=8),
       filt=st.sampled_from(["point", "point", "linear"]), address=st.sampled_from(["clamp", "wrap"]),
       seed=st.integers(0, 2**16))
def test_shared_index_parts_match_the_reference(taps, offs, filt, address, seed):
    _check_shared(taps, offs, filt, address, seed)


@pytest.mark.parametrize("taps, offs", [
    # (the last tap's offset is computed: it shares nothing)
    # two groups of equal offsets on one coordinate and sampler, interleaved
    ([(0, 0)] * 6, [(0.0, 0.0), (0.125, 0.125), (-0.25, -0.0), (0.125, 0.125), (1 / 3, 0.0)] + [(0.0, 0.0)] * 3),
    # equal offsets on one coordinate, two samplers (textures of different shapes)
    ([(0, 0), (0, 1), (0, 0), (0, 1), (0, 0)],
     [(0.125, 0.0), (-0.25, 0.0), (1 / 3, -0.0), (0.0, 0.0)] + [(0.0, 0.0)] * 4),
    # equal offsets on one sampler, two coordinates
    ([(0, 0), (1, 0), (0, 0), (1, 0), (0, 0)],
     [(0.0, 0.125), (0.0, 0.125), (-0.0, 0.125), (0.0, 0.125)] + [(0.0, 0.0)] * 4),
])
def test_shared_index_parts_keep_their_keys_apart(taps, offs):
    _check_shared(taps, offs, "point", "clamp", 7)


def _check_shared(taps, offs, filt, address, seed):
    rng = np.random.default_rng(seed)
    # two textures of different shapes: a part shared across samplers would address wrongly
    t0 = rg.Texture.from_array(rng.uniform(0, 1, (8, 8, 4)).astype(np.float32), format="A32B32G32R32F")
    t1 = rg.Texture.from_array(rng.uniform(0, 1, (4, 16, 4)).astype(np.float32), format="A32B32G32R32F")
    prog = assign_formats(rg.shader(_shared_listing(taps)), PROFILES["refrast"], {0: t0, 1: t1})
    n = 2 * 1024 + 8
    tcs = {Reg(File.TEXCOORD, k): np.c_[rng.uniform(-0.5, 1.5, (n, 2)), np.zeros((n, 1)), np.ones((n, 1))]
           for k in (0, 1)}
    constants = np.array([(u, v, 0.0, 0.5) for u, v in offs])
    constants[7] = (1.0, 1.0, 1.0, 1.0)
    inputs = RunInputs(n=n, attributes=tcs, constants=constants, textures={0: t0, 1: t1},
                       samplers={0: SamplerState.make(filter=filt, address=address),
                                 1: SamplerState.make(filter="point", address=address)})
    r = reference.run(prog, inputs).outputs[0]
    f = fast.run(prog, inputs).outputs[0]
    both_nan = np.isnan(r) & np.isnan(f)
    bad = np.nonzero((_bits(r) != _bits(f)) & ~both_nan)
    assert bad[0].size == 0, (bad, r[bad], f[bad])


def test_blur_taps_share_the_part_of_their_fixed_axis():
    # X blur: offsets (k du, 0) share the row part; Y blur: (0, k dv) the column part; the
    # listing is the shipped one, run as written
    from pathlib import Path
    from retrogpu.ir.ops import Op
    listing = (Path(__file__).resolve().parents[2] / "programs/dx9_rendermonkey_hdr/blur.psh").read_text()
    prog = assign_formats(rg.shader(listing), PROFILES["refrast"], {})
    tex = rg.Texture.from_array(np.zeros((4, 4, 4), dtype=np.float32), format="A32B32G32R32F")
    for axis, col, other in ((0, fast.C_SHV, fast.C_SHU), (1, fast.C_SHU, fast.C_SHV)):
        consts = np.zeros((7, 4))
        consts[:, axis] = (np.arange(7) - 3) / 128.0
        consts[3, 1 - axis] = -0.0                          # -0 and +0 give one texel
        inputs = RunInputs(n=16, attributes={Reg(File.TEXCOORD, 0): np.zeros((16, 4))}, constants=consts,
                           textures={0: tex}, samplers={0: SamplerState.make(filter="point", address="clamp")})
        code = fast.encode(prog, inputs)["code"]
        texld = code[:, fast.C_OP] == fast.OPCODE[Op.TEXLD]
        assert (code[texld, col] > 0).all() and len(set(code[texld, col])) == 1
        assert (code[texld, other] == 0).all()              # seven different offsets there
