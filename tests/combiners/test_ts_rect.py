"""NV_texture_shader rectangle operations (texel-unit lookups) under nv20, on both executors.

Expected values are worked by hand from NV_texture_shader / NV_texture_rectangle
(pipeline-semantics §2.2): TEXTURE_RECTANGLE looks up (s/q, t/q) in texels;
OFFSET_TEXTURE_RECTANGLE(_SCALE) is the offset_2d arithmetic then a rectangle lookup;
DOT_PRODUCT_TEXTURE_RECTANGLE looks up (dot[i-1], dot[i]). Point texel = floor(u).
"""

from fractions import Fraction as F

import numpy as np
import pytest

import retrogpu
from retrogpu.combiners import link, parse
from retrogpu.exec import fast, reference
from retrogpu.exec.common import RunInputs
from retrogpu.ir.assign import assign_formats
from retrogpu.ir.program import File, Op, Reg
from retrogpu.texture import SamplerState, Texture
from rc_helpers import as_frac

W, H = 5, 3
POINT = SamplerState.make(filter="point", address="clamp")
LINEAR = SamplerState.make(filter="linear", address="clamp")


def out_of(unit):
    return f"!!RC1.0\nout.rgb = tex{unit}; out.a = tex{unit}.a;"


def rect_texture():
    """Texel (row j, column i) has red = (5j + i)/255, alpha 1 (a 5x3 rectangle)."""
    j, i = np.mgrid[0:H, 0:W]
    v = (W * j + i) / 255.0
    return Texture.from_array(np.stack([v, v, v, np.ones_like(v)], axis=-1), kind="rect")


def red(col, row):
    return F(W * row + col, 255)


def both(prog, textures, samplers, tc):
    """Pixel 0 of one quad on the reference and the numba executor (asserting equal bits)."""
    attrs = {Reg(File.TEXCOORD, i): np.tile(np.asarray(v, dtype=np.float64), (4, 1)) for i, v in tc.items()}
    a = assign_formats(prog, "nv20", textures)
    inp = RunInputs(4, attributes=attrs, textures=textures, samplers=samplers)
    r = reference.run(a, inp).outputs[0]
    f = fast.run(a, inp).outputs[0]
    assert np.array_equal(r.view(np.uint64), f.view(np.uint64))
    return r[0]


def texlds(prog):
    return [i.attr("dim") for i in prog.instrs if i.op is Op.TEXLD]


@pytest.mark.parametrize("tc,smp,want", [
    ((7.0, 3.0, 0.0, 2.0), POINT, red(3, 1)),        # (s/q, t/q) = (3.5, 1.5): texel (3, 1)
    ((4.75, 2.25, 0.0, 1.0), POINT, red(4, 2)),      # no normalization: s = 4.75 is column 4
    ((9.0, -4.0, 0.0, 1.0), POINT, red(4, 0)),       # clamped to the edge texels
    # bilinear at (2, 1): u - 0.5 = 1.5, v - 0.5 = 0.5 -> the mean of red 1, 2, 6, 7 = 4/255
    ((2.0, 1.0, 0.0, 1.0), LINEAR, F(4, 255)),
])
def test_texture_rectangle(tc, smp, want):
    prog = link(parse("!!TS1.0\ntexture_rectangle();"), parse(out_of(0)))
    assert texlds(prog) == ["rect"]
    out = both(prog, {0: rect_texture()}, {0: smp}, {0: tc})
    assert as_frac(out[0]) == want and as_frac(out[3]) == 1


def test_offset_rectangle():
    # (du, dv) = (0.5, -0.25) (V8U8, NV decode: 64/128, -32/128); matrix (4, 0, 0, 4):
    # s' = 0.5 + 4 * 0.5 = 2.5, t' = 2.5 + 4 * (-0.25) = 1.5 -> texel (2, 1)
    ds = Texture.from_array(np.array([[[0.5, -0.25]]]), format="V8U8")
    prog = link(parse("!!TS1.0\ntexture_2d();\noffset_rectangle(tex0, 4.0, 0.0, 0.0, 4.0);"),
                parse(out_of(1)))
    assert texlds(prog) == ["2d", "rect"]
    out = both(prog, {0: ds, 1: rect_texture()}, {0: POINT, 1: POINT},
               {0: (0.5, 0.5, 0, 1), 1: (0.5, 2.5, 0, 1)})
    assert as_frac(out[0]) == red(2, 1)


def test_offset_rectangle_scale():
    # X8L8V8U8 (du, dv, L) = (0.5, -0.25, 1); as above texel (2, 1) = 7/255, then
    # rgb *= clamp01(0.25 + 0.5 * L) = 0.75 -> 21/4 / 255 rounds to 5/255; alpha is not scaled
    ds = Texture.from_array(np.array([[[0.5, -0.25, 1.0]]]), format="X8L8V8U8")
    prog = link(parse("!!TS1.0\ntexture_2d();\noffset_rectangle_scale(tex0, 4.0, 0.0, 0.0, 4.0, 0.5, 0.25);"),
                parse(out_of(1)))
    out = both(prog, {0: ds, 1: rect_texture()}, {0: POINT, 1: POINT},
               {0: (0.5, 0.5, 0, 1), 1: (0.5, 2.5, 0, 1)})
    want = red(2, 1) * F(3, 4)
    assert abs(as_frac(out[0]) - want) <= F(1, 2 * 255)
    assert as_frac(out[3]) == 1


def test_dot_product_rectangle():
    # white normal map: tex0 = (1, 1, 1), dot = s + t + r. dot1 = 1.25 + 1 + 0.25 = 2.5,
    # dot2 = 1 + 0.5 + 0 = 1.5 -> rectangle texel (2, 1)
    white = Texture.from_array(np.ones((1, 1, 4)), format="A8R8G8B8")
    prog = link(parse("!!TS1.0\ntexture_2d();\ndot_product_rectangle_1of2(tex0);\n"
                      "dot_product_rectangle_2of2(tex0);"), parse(out_of(2)))
    assert texlds(prog) == ["2d", "rect"]
    out = both(prog, {0: white, 2: rect_texture()}, {0: POINT, 2: POINT},
               {0: (0.5, 0.5, 0, 1), 1: (1.25, 1.0, 0.25, 1), 2: (1.0, 0.5, 0.0, 1)})
    assert as_frac(out[0]) == red(2, 1)


def test_rect_op_on_a_2d_texture_and_2d_op_on_a_rect_texture_are_refused():
    rect = parse("!!TS1.0\ntexture_rectangle();")
    flat = parse("!!TS1.0\ntexture_2d();")
    tex2d = Texture.from_array(np.ones((4, 4, 4)))
    for prog, tex in ((rect, tex2d), (flat, rect_texture())):
        prog = link(prog, parse(out_of(0)))
        for ex in (reference, fast):
            with pytest.raises(retrogpu.DeviceError, match="rectangle"):
                a = assign_formats(prog, "nv20", {0: tex})
                ex.run(a, RunInputs(4, textures={0: tex}, samplers={0: POINT}))


def test_rect_texture_with_a_wrapping_sampler_is_refused():
    prog = link(parse("!!TS1.0\ntexture_rectangle();"), parse(out_of(0)))
    tex = rect_texture()
    a = assign_formats(prog, "nv20", {0: tex})
    for smp in ({}, {0: SamplerState.make(address="wrap")}, {0: SamplerState.make(address="mirror")}):
        for ex in (reference, fast):
            with pytest.raises(retrogpu.DeviceError, match="rectangle"):
                ex.run(a, RunInputs(4, textures={0: tex}, samplers=smp))
