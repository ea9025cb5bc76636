"""!!RC1.0 parsing: grammar forms, nvparse's validation errors with line:col, round trips."""

import pytest

import retrogpu
from retrogpu.combiners import parse
from retrogpu.combiners.rc import parse_source
from retrogpu.ir import File, Op, SrcMod

SPEC_EXAMPLE = """!!RC1.0
const0 = (0.5, 0.5, 1.0, 1.0);
{                                         // stage 0: N.L bump
  rgb   { spare0 = expand(tex0) . expand(col0); scale_by_two(); }
  alpha { spare0 = tex0.a; }
}
{                                         // stage 1 with an RC2 local constant
  const1 = (1.0, 0.8, 0.6, 1.0);
  rgb   { discard = spare0 * const1; discard = unsigned_invert(spare0) * tex1; spare1 = mux(); }
  alpha { spare1 = -half_bias(spare0.b); bias_by_negative_one_half_scale_by_two(); }
}
clamp_color_sum();
final_product = spare1 * const0;
out.rgb = lerp(fog.a, final_product, fog.rgb) + zero;
out.a   = unsigned(spare1.a);
"""


def test_spec_example_parses_and_lowers():
    p = parse(SPEC_EXAMPLE, "ex.rc")
    assert p.isa == "rc"
    src = p.source.rc
    assert src.general_count == 2 and src.uses_stage_constants
    assert src.final.clamp is True
    # the global constant is CONST 0; stage 1's local const1 is CONST 2 + 2*1 + 1 = 5
    assert dict(p.constants) == {0: (0.5, 0.5, 1.0, 1.0), 5: (1.0, 0.8, 0.6, 1.0)}
    assert p.stage_constants == ((1, 1, (1.0, 0.8, 0.6, 1.0)),)
    muls = [i for i in p.instrs if i.op is Op.MUL and i.attr("stage") == 1 and i.dst.mask == "xyz"]
    assert any(s.reg.file is File.CONST and s.reg.index == 5 for i in muls for s in i.srcs)
    # mux: CD when spare0.a >= 0.5
    mux = [i for i in p.instrs if i.op is Op.CNDGE]
    assert len(mux) == 1 and mux[0].srcs[0].reg.file is File.TEMP and mux[0].srcs[0].swizzle == "wwww"
    # dot product in stage 0 reads expand() = unsigned then bx2
    dp = [i for i in p.instrs if i.op is Op.DP3]
    assert dp[0].srcs[0].mods == (SrcMod.UNSIGNED, SrcMod.BX2)
    # the scale_by_two is a shift of 1; bias_by_negative_one_half_scale_by_two is bias -0.5, shift 1
    outs = [i for i in p.instrs if i.attr("unit") == "alu" and i.attr("stage") is not None]
    assert any(i.dst.shift == 1 and i.dst.bias == 0.0 and i.dst.mask == "xyz" for i in outs)
    assert any(i.dst.shift == 1 and i.dst.bias == -0.5 and i.dst.mask == "w" for i in outs)


def test_facade_dispatches_rc_text():
    import retrogpu.frontend as fe
    p = fe.shader("!!RC1.0\nout.rgb = col0;\n")
    assert p.isa == "rc"


def test_general_stage_is_products_then_outputs():
    p = parse("!!RC1.0\n{ rgb { discard = col0 * col1; spare1 = tex0 * tex1; spare0 = sum(); }\n"
              "  alpha { discard = col0.a * col1.a; discard = one; spare1 = sum(); } }\nout.rgb = spare0;")
    stage = [b for b in p.bundles if any(i.attr("stage") == 0 for i in b)]
    assert len(stage) == 2
    prods, outs = stage
    assert {i.attr("unit") for i in prods} == {"product"}
    assert {i.dst.mask for i in prods} == {"xyz", "w"}      # rgb and alpha portions together
    assert {i.attr("unit") for i in outs} == {"alu"}
    sums = [i for i in outs if i.op is Op.ADD]
    assert len(sums) == 2 and all(s.reg.file is File.SCRATCH for i in sums for s in i.srcs)
    # the CD output spare1.rgb is written straight from its product (one rounding)
    assert [i.op for i in outs if i.op is not Op.ADD] == [Op.MUL]


def test_stage_without_sum_is_one_bundle():
    p = parse("!!RC1.0\n{ rgb { spare0 = col0 * col1; scale_by_four(); } alpha { spare0 = col0; } }\n"
              "out.rgb = spare0;")
    stage = [b for b in p.bundles if any(i.attr("stage") == 0 for i in b)]
    assert len(stage) == 1 and len(stage[0]) == 2


@pytest.mark.parametrize("text", [
    "!!RC1.0\nout.rgb = col0;",
    "!!RC1.0\nout.a = col0.b;",
    "!!RC1.0\nout.a = fog; out.rgb = col0 * col1 + fog;",
    "!!RC1.0\nout.rgb = col0 + col1;",
    "!!RC1.0\nout.rgb = fog + lerp(col0, col1, tex0);",
    "!!RC1.0\nfinal_product = col0 * col1; clamp_color_sum(); out.rgb = final_product;",
    "!!RC1.0\nout.rgb = color_sum * unsigned_invert(tex0.a);",
    "!!RC1.0\nconst0 = (1, 0, 0, 1); const1 = (0, 1, 0, 1);\n{ rgb { spare0 = const0 . const1; } }\nout.rgb = spare0;",
    "!!RC1.0\n{ alpha { spare0 = -expand(tex0.b) * half_bias(col0); scale_by_four(); } }\nout.a = spare0;",
    "!!RC1.0\n{ const0 = (0.1, 0.2, 0.3, 0.4); rgb { spare0 = col0 . col1; spare1 = tex0 . tex1; } }\nout.rgb = spare1;",
    "!!RC1.0\n{ rgb { col0 = unsigned(tex0) * one; col1 = -one * zero; } }\nout.rgb = col0 + col1;",
    "!!RC1.0 /* block\ncomment */ # hash\nout.rgb = col0; // end",
    SPEC_EXAMPLE,
])
def test_round_trip(text):
    p = parse(text)
    t1 = p.to_text()
    p2 = parse(t1)
    assert p2 == p
    assert p2.source == p.source
    assert p2.to_text() == t1


def test_nvparse_final_forms():
    f = parse_source("!!RC1.0\nout.rgb = col0 * col1 + fog;").final
    a, b, c, d = f.rgb
    assert (a.reg.name, b.reg.name, c.reg.name, d.reg.name) == ("col0", "col1", "zero", "fog")
    f = parse_source("!!RC1.0\nout.rgb = col0 + col1;").final
    a, b, c, d = f.rgb
    assert (a.reg.name, b.reg.name, b.mapping, c.reg.name, d.reg.name) == \
        ("col0", "zero", "unsigned_invert", "zero", "col1")
    f = parse_source("!!RC1.0\nout.rgb = tex0;").final
    assert [m.reg.name for m in f.rgb] == ["zero", "zero", "zero", "tex0"]
    # nvparse swaps color_sum out of A
    f = parse_source("!!RC1.0\nout.rgb = color_sum * tex0;").final
    assert f.rgb[0].reg.name == "tex0" and f.rgb[1].reg.name == "color_sum"
    f = parse_source("!!RC1.0\nout.rgb = color_sum + tex0;").final
    # A = color_sum, B = one, C = 0, D = tex0; nvparse's first swap makes it A = one, B = color_sum
    a, b, c, d = f.rgb
    assert (a.reg.name, a.mapping, b.reg.name, d.reg.name) == ("zero", "unsigned_invert", "color_sum", "tex0")
    # a missing out.a is zero; the default colour-sum clamp is off (nvparse)
    f = parse_source("!!RC1.0\nout.rgb = color_sum;").final
    assert f.alpha is None and f.g().reg.name == "zero" and f.clamp is False


def test_missing_general_stage_is_synthesized():
    src = parse_source("!!RC1.0\nout.rgb = col0;")
    assert src.generals == () and src.general_count == 1


ERRORS = [
    # (text, error class, line, col, message fragment)
    ("!!RC1.0\n{ rgb { const0 = col0; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 9,
     "writing to a read-only register"),
    ("!!RC1.0\n{ rgb { zero = col0; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 9,
     "read-only"),
    ("!!RC1.0\n{ rgb { spare0 = col0; spare0 = col1; } }\nout.rgb = spare0;",
     retrogpu.ShaderValidationError, 2, 24, "writing to same register twice"),
    ("!!RC1.0\n{ rgb { spare0 = col0 * col1; spare1 = col0 * col1; spare0 = sum(); } }\nout.rgb = spare0;",
     retrogpu.ShaderValidationError, 2, 53, "writing to same register twice"),
    ("!!RC1.0\n{ alpha { spare0 = col0 . col1; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 11,
     "dot used in alpha portion"),
    ("!!RC1.0\n{ rgb { spare0 = col0.b; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 18,
     "blue register used in rgb portion"),
    ("!!RC1.0\n{ alpha { spare0 = col0.rgb; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 20,
     "rgb register used in alpha portion"),
    ("!!RC1.0\n{ rgb { spare0 = discard; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 18,
     "reading from discard"),
    ("!!RC1.0\n{ rgb { spare0 = fog.a; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 18,
     "final register used in general combiner"),
    ("!!RC1.0\n{ alpha { spare0 = fog; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 20,
     "final register used in general combiner"),
    ("!!RC1.0\n{ rgb { spare0 = final_product; } }\nout.rgb = spare0;", retrogpu.ShaderValidationError, 2, 18,
     "final register used in general combiner"),
    ("!!RC1.0\n{ rgb { spare0 = col0; } rgb { spare1 = col0; } }\nout.rgb = spare0;",
     retrogpu.ShaderValidationError, 2, 26, "portion declared twice"),
    ("!!RC1.0\n{ const0 = (1,1,1,1); const0 = (0,0,0,0); rgb { spare0 = col0; } }\nout.rgb = spare0;",
     retrogpu.ShaderValidationError, 2, 23, "local constant set twice"),
    ("!!RC1.0\nout.rgb = final_product;", retrogpu.ShaderValidationError, 2, 11, "final_product used but not set"),
    ("!!RC1.0\nfinal_product = color_sum * col0; out.rgb = final_product;", retrogpu.ShaderValidationError,
     2, 17, "invalid input register for final_product"),
    ("!!RC1.0\nfinal_product = col0.b * col0; out.rgb = final_product;", retrogpu.ShaderValidationError,
     2, 17, "blue register used in final_product"),
    ("!!RC1.0\nout.a = color_sum;", retrogpu.ShaderValidationError, 2, 9, "invalid input register for final alpha"),
    ("!!RC1.0\nout.a = col0.rgb;", retrogpu.ShaderValidationError, 2, 9, "rgb register used in final alpha"),
    ("!!RC1.0\nout.rgb = lerp(color_sum, col0, col1);", retrogpu.ShaderValidationError, 2, 16,
     "invalid input register for final rgb"),
    ("!!RC1.0\nout.rgb = col0.b;", retrogpu.ShaderValidationError, 2, 11, "blue register used in final rgb"),
    ("!!RC1.0\nout.rgb = discard;", retrogpu.ShaderValidationError, 2, 11, "invalid input register for final rgb"),
    ("!!RC1.0\n" + "{ rgb { spare0 = col0; } }\n" * 9 + "out.rgb = spare0;", retrogpu.ShaderValidationError,
     10, 1, "9 general combiners specified, only 8 supported"),
    # syntax
    ("!!RC1.1\nout.rgb = col0;", retrogpu.ShaderSyntaxError, 1, 1, "!!RC1.0"),
    ("out.rgb = col0;", retrogpu.ShaderSyntaxError, 1, 1, "!!RC1.0"),
    ("!!RC1.0\nout.rgb = col2;", retrogpu.ShaderSyntaxError, 2, 11, "unrecognized token"),
    ("!!RC1.0\nout.rgb = col0", retrogpu.ShaderSyntaxError, 2, 15, "expected ';'"),
    ("!!RC1.0\n{ rgb { spare0 = col0 * col1; spare0 = mux(); } }\nout.rgb = spare0;", retrogpu.ShaderSyntaxError,
     2, 31, "mux()/sum()"),
    ("!!RC1.0\n{ rgb { spare0 = col0 . col1; spare1 = col0 * col1; discard = sum(); } }\nout.rgb = spare0;",
     retrogpu.ShaderSyntaxError, 2, 53, "mux()/sum()"),
    ("!!RC1.0\n{ rgb { scale_by_two(); spare0 = col0; } }\nout.rgb = spare0;", retrogpu.ShaderSyntaxError,
     2, 25, "last statement"),
    ("!!RC1.0\n{ rgb { } }\nout.rgb = spare0;", retrogpu.ShaderSyntaxError, 2, 3, "empty rgb portion"),
    ("!!RC1.0\n{ }\nout.rgb = spare0;", retrogpu.ShaderSyntaxError, 2, 3, "portion"),
    ("!!RC1.0\nout.rgb = expand(col0);", retrogpu.ShaderSyntaxError, 2, 11, "not allowed in the final"),
    ("!!RC1.0\nout.rgb = -col0;", retrogpu.ShaderSyntaxError, 2, 11, "negation"),
    ("!!RC1.0\n{ rgb { spare0 = -unsigned(col0); } }\nout.rgb = spare0;", retrogpu.ShaderSyntaxError, 2, 19,
     "'-' cannot"),
    ("!!RC1.0\nout.rgb = col0; out.rgb = col1;", retrogpu.ShaderSyntaxError, 2, 17, "twice"),
    ("!!RC1.0\nout.rgb = col0; { rgb { spare0 = col0; } }", retrogpu.ShaderSyntaxError, 2, 17, "before the final"),
    ("!!RC1.0\n{ rgb { spare0 = col0; } }\nconst0 = (1, 1, 1, 1);\nout.rgb = spare0;", retrogpu.ShaderSyntaxError,
     3, 1, "before the general"),
    ("!!RC1.0\nconst0 = (1, 1, 1);\nout.rgb = col0;", retrogpu.ShaderSyntaxError, 2, 18, "expected ','"),
    ("!!RC1.0\n/* never closed\nout.rgb = col0;", retrogpu.ShaderSyntaxError, 2, 1, "end-of-file in comment"),
    ("!!RC1.0\nout.rgb = col0 @;", retrogpu.ShaderSyntaxError, 2, 16, "unrecognized character"),
    ("!!RC1.0\n", retrogpu.ShaderSyntaxError, 2, 1, "final combiner"),
    ("!!RC1.0\nconst0 = (1e999, 0, 0, 0);\nout.rgb = col0;", retrogpu.ShaderSyntaxError, 2, 11, "not finite"),
]


@pytest.mark.parametrize("text,cls,line,col,frag", ERRORS)
def test_errors_carry_line_and_column(text, cls, line, col, frag):
    with pytest.raises(cls) as ei:
        parse(text, "bad.rc")
    e = ei.value
    assert frag in str(e)
    assert (e.file, e.line, e.col) == ("bad.rc", line, col), str(e)
    assert str(e).startswith(f"bad.rc:{line}:{col}: ")


def test_constants_are_clamped_when_specified():
    # Hardware: NV_register_combiners: constant colours are clamped to [0, 1] when specified.
    p = parse("!!RC1.0\nconst0 = (-0.5, 1.5, 0.25, 2);\nout.rgb = const0;")
    assert dict(p.constants)[0] == (0.0, 1.0, 0.25, 1.0)
    assert "(-0.5, 1.5, 0.25, 2.0)" in p.to_text()     # the listing keeps what was written


def test_non_string_text():
    with pytest.raises(retrogpu.ShaderSyntaxError):
        parse(b"!!RC1.0 out.rgb = col0;")
