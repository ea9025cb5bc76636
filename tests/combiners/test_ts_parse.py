"""!!TS1.0 parsing: every operation, stage-placement rules, errors with line:col, round trips."""

import pytest

import retrogpu
from retrogpu.combiners import link, parse
from retrogpu.ir import File, Op, SrcMod

SLIDE13_TS = """!!TS1.0
texture_cube_map();
dot_product_2d_1of2(tex0);
dot_product_2d_2of2(tex0);
"""

VALID = [
    "!!TS1.0\nnop();",
    "!!TS1.0\ntexture_1d(); texture_2d(); texture_rectangle(); texture_cube_map();",
    "!!TS1.0\ntexture_3d();",
    "!!TS1.0\ntexture_1d(); texture_2d(); texture_cube_map(); texture_3d();",
    "!!TS1.0\npass_through(); cull_fragment(GEQUAL_TO_ZERO, LESS_THAN_ZERO, GEQUAL_TO_ZERO, LESS_THAN_ZERO);",
    "!!TS1.0\ntexture_2d(); offset_2d(tex0, 0.5, -0.25, 0.25, 0.5);",
    "!!TS1.0\ntexture_2d(); offset_2d_scale(tex0, 1, 0, 0, 1, 2.0, -0.5);",
    "!!TS1.0\ntexture_2d(); offset_rectangle(tex0, 1, 0, 0, 1); offset_rectangle_scale(tex0, 1, 0, 0, 1, 1, 0);",
    "!!TS1.0\ntexture_2d(); dependent_ar(tex0); dependent_gb(tex1);",
    SLIDE13_TS,
    "!!TS1.0\ntexture_2d(); dot_product_rectangle_1of2(expand(tex0)); dot_product_rectangle_2of2(expand(tex0));",
    "!!TS1.0\ntexture_2d(); dot_product_depth_replace_1of2(tex0); dot_product_depth_replace_2of2(tex0);",
    "!!TS1.0\ntexture_2d(); dot_product_cube_map_1of3(tex0); dot_product_cube_map_2of3(tex0); "
    "dot_product_cube_map_3of3(tex0);",
    "!!TS1.0\ntexture_2d(); dot_product_3d_1of3(tex0); dot_product_3d_2of3(tex0); dot_product_3d_3of3(tex0);",
    "!!TS1.0\ntexture_2d(); dot_product_reflect_cube_map_eye_from_qs_1of3(expand(tex0)); "
    "dot_product_reflect_cube_map_eye_from_qs_2of3(expand(tex0)); dot_product_reflect_cube_map_eye_from_qs_3of3(expand(tex0));",
    "!!TS1.0\ntexture_2d(); dot_product_reflect_cube_map_const_eye_1of3(tex0, 0, 0, -1); "
    "dot_product_reflect_cube_map_const_eye_2of3(tex0); dot_product_reflect_cube_map_const_eye_3of3(tex0);",
    "!!TS1.0\ntexture_2d(); dot_product_cube_map_and_reflect_cube_map_eye_from_qs_1of3(tex0); "
    "dot_product_cube_map_and_reflect_cube_map_eye_from_qs_2of3(tex0); "
    "dot_product_cube_map_and_reflect_cube_map_eye_from_qs_3of3(tex0);",
    "!!TS1.0\ntexture_2d(); dot_product_cube_map_and_reflect_cube_map_const_eye_1of3(tex0, 0.5, 0.5, -1); "
    "dot_product_cube_map_and_reflect_cube_map_const_eye_2of3(tex0); "
    "dot_product_cube_map_and_reflect_cube_map_const_eye_3of3(tex0);",
]


RECT = [v for v in VALID if "rectangle" in v]
VALID = [v for v in VALID if "rectangle" not in v]


@pytest.mark.parametrize("text", RECT)
def test_rectangle_lookups_round_trip_and_lower_to_rect_texld(text):
    from retrogpu.combiners.ts import parse_source
    from retrogpu.ir.program import Op
    src = parse_source(text)
    assert parse_source(src.to_text()) == src
    dims = [i.attr("dim") for i in parse(text, "r.ts").instrs if i.op is Op.TEXLD]
    assert dims.count("rect") == sum(text.count(op) for op in ("texture_rectangle", "offset_rectangle",
                                                                   "rectangle_2of2"))


@pytest.mark.parametrize("text", VALID)
def test_round_trip(text):
    p = parse(text)
    assert p.isa == "ts"
    t = p.to_text()
    p2 = parse(t)
    assert p2 == p and p2.source == p.source and p2.to_text() == t


def test_slide13_lowers_like_texm3x2():
    """The lowering conventions: DP3 x.x <- tc1, t0; DP3 x.y <- tc2, t0; TEXLD t2 <- x."""
    p = parse(SLIDE13_TS)
    ins = [i for i in p.instrs if i.op in (Op.DP3, Op.TEXLD)]
    t0, d1, d2, t2 = ins
    assert t0.attr("dim") == "cube" and t0.attr("sampler") == 0
    assert d1.dst.mask == "x" and d1.srcs[0].reg == d1.srcs[0].reg.__class__(File.TEXCOORD, 1)
    assert d2.dst.mask == "y" and d2.dst.reg == d1.dst.reg and d2.srcs[1].reg.file is File.TEX
    assert d1.attr("unit") == d2.attr("unit") == "texaddr"
    assert t2.srcs[0].reg == d1.dst.reg and t2.attr("project") == "none" and t2.attr("sampler") == 2


def test_expand_mapping_and_const_eye():
    p = parse(next(v for v in VALID if "const_eye_1of3(tex0, 0, 0, -1)" in v))
    dps = [i for i in p.instrs if i.op is Op.DP3 and i.srcs[0].reg.file is File.TEXCOORD]
    assert all(i.srcs[1].mods == () for i in dps)
    lits = set(p.literals)
    assert (0.0, 0.0, -1.0, 0.0) in lits
    p = parse(next(v for v in VALID if "eye_from_qs_1of3(expand" in v))
    dps = [i for i in p.instrs if i.op is Op.DP3 and i.srcs[0].reg.file is File.TEXCOORD]
    assert all(i.srcs[1].mods == (SrcMod.BX2,) for i in dps)


def test_depth_replace_sets_depth_output():
    p = parse(next(v for v in VALID if "depth_replace" in v))
    assert p.depth_output
    assert any(i.dst is not None and i.dst.reg.file is File.DEPTHOUT for i in p.instrs)
    assert sum(i.op is Op.TEXKILL for i in p.instrs) == 2


def test_link_slide13():
    prog = link(parse(SLIDE13_TS), parse("!!RC1.0\nout.rgb = tex2; out.a = tex2.a;"))
    assert prog.isa == "rc" and prog.source.uses_texture_shader
    # texture-shader results feed the combiners: no conventional GL texturing left
    assert [i.attr("sampler") for i in prog.instrs if i.op is Op.TEXLD] == [0, 2]
    assert "!!TS1.0" in prog.to_text() and "!!RC1.0" in prog.to_text()
    prog2 = link(SLIDE13_TS, "!!RC1.0\nout.rgb = tex2; out.a = tex2.a;")
    assert prog2 == prog


def test_link_wrong_kinds():
    rc = parse("!!RC1.0\nout.rgb = col0;")
    with pytest.raises(retrogpu.ShaderSyntaxError):
        link(rc, rc)
    with pytest.raises(retrogpu.ShaderSyntaxError):
        link(parse(SLIDE13_TS), parse(SLIDE13_TS))
    with pytest.raises(retrogpu.ShaderSyntaxError):
        link(3, rc)


ERRORS = [
    ("!!TS1.0\ntexture_2d(); texture_2d(); texture_2d(); texture_2d(); texture_2d();",
     retrogpu.ShaderValidationError, 2, 57, "too many instructions"),
    ("!!TS1.0\ndot_product_2d_2of2(tex0);", retrogpu.ShaderValidationError, 2, 1, "prior stage missing"),
    ("!!TS1.0\ntexture_2d(); texture_2d(); dot_product_2d_2of2(tex0);", retrogpu.ShaderValidationError, 2, 29,
     "stage mismatch"),
    ("!!TS1.0\ntexture_2d(); dot_product_2d_1of2(tex0); dot_product_rectangle_2of2(tex0);",
     retrogpu.ShaderValidationError, 2, 15, "incomplete"),
    ("!!TS1.0\ndependent_ar(tex0);", retrogpu.ShaderValidationError, 2, 1, "invalid texture reference"),
    ("!!TS1.0\ntexture_2d(); dot_product_2d_1of2(tex1); dot_product_2d_2of2(tex0);",
     retrogpu.ShaderValidationError, 2, 15, "invalid texture reference"),
    ("!!TS1.0\nnop(); dependent_gb(tex0);", retrogpu.ShaderValidationError, 2, 8, "no output on referenced texture"),
    ("!!TS1.0\ncull_fragment(GEQUAL_TO_ZERO, GEQUAL_TO_ZERO, GEQUAL_TO_ZERO, GEQUAL_TO_ZERO); offset_2d(tex0, 1, 0, 0, 1);",
     retrogpu.ShaderValidationError, 2, 80, "no output"),
    ("!!TS1.0\ntexture_2d(); dot_product_2d_1of2(tex0);", retrogpu.ShaderValidationError, 2, 15, "incomplete"),
    ("!!TS1.0\ntexture_2d(); dot_product_cube_map_1of3(tex0); dot_product_cube_map_2of3(tex0);",
     retrogpu.ShaderValidationError, 2, 48, "incomplete"),
    ("!!TS1.0\ntexture_2d(); texture_2d(); dot_product_cube_map_1of3(tex0); dot_product_cube_map_2of3(tex0); "
     "dot_product_cube_map_3of3(tex0);", retrogpu.ShaderValidationError, 2, 95, "too many"),
    ("!!TS1.0\ntexture_2d()", retrogpu.ShaderSyntaxError, 2, 13, "expected ';'"),
    ("!!TS1.0\ntexture_4d();", retrogpu.ShaderSyntaxError, 2, 1, "unrecognized token"),
    ("!!TS1.0\ntexture_2d(); dependent_ar(tex9);", retrogpu.ShaderSyntaxError, 2, 28, "tex0..tex3"),
    ("!!TS1.0\ntexture_2d(); offset_2d(tex0, 1, 0, 0);", retrogpu.ShaderSyntaxError, 2, 38, "expected ','"),
    ("!!TS1.0\ncull_fragment(GEQUAL, LESS, LESS, LESS);", retrogpu.ShaderSyntaxError, 2, 15, "GEQUAL_TO_ZERO"),
    ("!!TS1.0\n", retrogpu.ShaderSyntaxError, 2, 1, "at least one"),
    ("!!TS1.0\ntexture_2d(); dependent_ar(expand(tex0));", retrogpu.ShaderSyntaxError, 2, 28, "tex0..tex3"),
]


@pytest.mark.parametrize("text,cls,line,col,frag", ERRORS)
def test_errors(text, cls, line, col, frag):
    with pytest.raises(cls) as ei:
        parse(text, "bad.ts")
    e = ei.value
    assert frag in str(e), str(e)
    assert (e.line, e.col) == (line, col), str(e)
