"""Texture-shader operations run through assign_formats + the reference executor (nv20)."""

from fractions import Fraction as F

import numpy as np
import pytest

from retrogpu.combiners import link, parse
from retrogpu.texture import SamplerState, Texture
from rc_helpers import as_frac, run

OUT_T1 = "!!RC1.0\nout.rgb = tex1; out.a = tex1.a;"
POINT = SamplerState(filter="point")


def grid_texture(n=8):
    """Texel (row j, column i) has red = (8j + i)/255, alpha 1."""
    v = (np.arange(n * n).reshape(n, n)) / 255.0
    return Texture.from_array(np.stack([v, v, v, np.ones_like(v)], axis=-1), format="A8R8G8B8"), v


def test_pass_through_clamps_coordinates():
    prog = link(parse("!!TS1.0\npass_through();"), parse("!!RC1.0\nout.rgb = tex0; out.a = tex0.a;"))
    out, _ = run(prog, tc={0: (51 / 255, 1.5, -0.2, 102 / 255)})
    assert [as_frac(x) for x in out] == [F(51, 255), F(1), F(0), F(102, 255)]


@pytest.mark.parametrize("tc,alive", [((0.1, -0.1, 0.0, 1.0), True), ((0.1, 0.1, 0.0, 1.0), False),
                                      ((-0.1, -0.1, 0.0, 1.0), False), ((0.0, -1.0, 0.5, 0.0), True)])
def test_cull_fragment(tc, alive):
    prog = link(parse("!!TS1.0\ncull_fragment(GEQUAL_TO_ZERO, LESS_THAN_ZERO, GEQUAL_TO_ZERO, GEQUAL_TO_ZERO);"),
                parse("!!RC1.0\nout.rgb = col0;"))
    _, r = run(prog, tc={0: tc})
    assert bool(r.alive.all()) is alive and bool(r.alive.any()) is alive


def test_dependent_ar_and_gb():
    src = Texture.from_array(np.array([[[0.1, 0.3, 0.6, 0.9]]]), format="A8R8G8B8")
    lut, v = grid_texture()
    for op, (s, t) in (("dependent_ar", (0.9, 0.1)), ("dependent_gb", (0.3, 0.6))):
        prog = link(parse(f"!!TS1.0\ntexture_2d();\n{op}(tex0);"), parse(OUT_T1))
        out, _ = run(prog, textures={0: src, 1: lut}, samplers={0: POINT, 1: POINT}, tc={0: (0.5, 0.5, 0, 1)})
        # the source texel decodes to k/255; point sampling picks floor(coord * 8)
        s8 = int(round(s * 255)) / 255 * 8
        t8 = int(round(t * 255)) / 255 * 8
        assert as_frac(out[0]) == F(int(8 * int(t8) + int(s8)), 255), op


def test_offset_2d():
    # (du, dv) = (64/128, -32/128) with the NV decode; matrix (a1, a2, a3, a4) = (0.5, 0, 0, 0.5):
    # s' = s + 0.5 du = s + 0.25, t' = t + 0.5 dv = t - 0.125
    ds = Texture.from_array(np.array([[[0.5, -0.25]]]), format="V8U8")
    lut, v = grid_texture()
    prog = link(parse("!!TS1.0\ntexture_2d();\noffset_2d(tex0, 0.5, 0.0, 0.0, 0.5);"), parse(OUT_T1))
    out, _ = run(prog, textures={0: ds, 1: lut}, samplers={0: POINT, 1: POINT},
                 tc={0: (0.5, 0.5, 0, 1), 1: (1.5 / 8, 4.5 / 8, 0, 1)})
    col, row = int((1.5 / 8 + 0.25) * 8), int((4.5 / 8 - 0.125) * 8)
    assert (col, row) == (3, 3)
    assert as_frac(out[0]) == F(8 * row + col, 255)


def test_dot_product_depth_replace():
    white = Texture.from_array(np.ones((1, 1, 4)), format="A8R8G8B8")
    prog = link(parse("!!TS1.0\ntexture_2d();\ndot_product_depth_replace_1of2(tex0);\n"
                      "dot_product_depth_replace_2of2(tex0);"), parse("!!RC1.0\nout.rgb = col0;"))
    assert prog.depth_output
    # depth = (0.25 + 0 + 0) / (0.5 + 0 + 0) = 0.5 exactly
    _, r = run(prog, textures={0: white}, samplers={0: POINT},
               tc={0: (0.5, 0.5, 0, 1), 1: (0.25, 0, 0, 1), 2: (0.5, 0, 0, 1)})
    assert np.all(r.depth == 0.5) and r.alive.all()
    # outside [0, 1]: the fragment is rejected
    _, r = run(prog, textures={0: white}, samplers={0: POINT},
               tc={0: (0.5, 0.5, 0, 1), 1: (0.75, 0, 0, 1), 2: (0.5, 0, 0, 1)})
    assert not r.alive.any()


def test_reflect_const_eye_picks_the_reflected_face():
    # N = (0, 0, 1) from unit dots with a white normal map (dot = s + t + r); E = (0, 0, -1) const eye
    # R = 2 (N.E)/(N.N) N - E = (0, 0, -2) + (0, 0, 1) = (0, 0, -1): the -Z face (index 5)
    white = Texture.from_array(np.ones((1, 1, 4)), format="A8R8G8B8")
    faces = np.zeros((6, 2, 2, 4))
    for f in range(6):
        faces[f] = (10 * (f + 1)) / 255
    cube = Texture.from_array(faces, format="A8R8G8B8", kind="cube")
    prog = link(parse("!!TS1.0\ntexture_2d();\ndot_product_reflect_cube_map_const_eye_1of3(tex0, 0, 0, -1);\n"
                      "dot_product_reflect_cube_map_const_eye_2of3(tex0);\n"
                      "dot_product_reflect_cube_map_const_eye_3of3(tex0);"),
                parse("!!RC1.0\nout.rgb = tex3; out.a = tex3.a;"))
    out, _ = run(prog, textures={0: white, 3: cube}, samplers={0: POINT, 3: POINT},
                 tc={0: (0.5, 0.5, 0, 1), 1: (0, 0, 0, 1), 2: (0, 0, 0, 1), 3: (0, 0, 1, 1)})
    assert as_frac(out[0]) == F(60, 255)
