"""assign_formats: every destination stamped, the documented conversions inserted; check_program."""

import pytest

import retrogpu as rg
from retrogpu import formats
from retrogpu.ir import Bundle, Dst, File, Instr, Op, Program, Reg, Src, attrs
from retrogpu.ir.assign import assign_formats
from retrogpu.ir.check import check_program

SLIDE13 = "ps_1_1\ntex t0\ntexm3x2pad t1, t0\ntexm3x2tex t2, t0\nmov r0, t2\n"


def _sig(fmt):
    return {0: fmt, 1: fmt, 2: "A8R8G8B8", 3: fmt}


def test_every_destination_has_a_format():
    for name, text in (("nv20", SLIDE13), ("r300", "ps_2_0\ndcl t0\ndcl_2d s0\ntexld_pp r0, t0, s0\nmov oC0, r0\n")):
        p = assign_formats(rg.shader(text), name, _sig("G16R16"))
        assert all(i.dst.fmt is not None for i in p.instrs if i.dst is not None)
        check_program(p, assigned=True)


def test_slide13_formats_under_nv20():
    p = assign_formats(rg.shader(SLIDE13), "nv20", {0: "G16R16", 2: "A8R8G8B8"})
    by = {(i.op, i.dst.reg if i.dst else None): i.dst.fmt for i in p.instrs if i.dst is not None}
    assert by[(Op.TEXLD, Reg(File.TEX, 0))] is formats.UNORM16        # HILO filtered at 16 bits
    assert by[(Op.DP3, Reg(File.SCRATCH, 0))] is formats.FP32         # texture-address unit
    assert by[(Op.TEXLD, Reg(File.TEX, 2))] is formats.UNORM8
    assert by[(Op.MOV, Reg(File.TEMP, 0))] is formats.S9_NV           # combiner arithmetic
    # t2 is converted into the 9-bit file before the arithmetic mov reads it
    conv = [i for i in p.instrs if i.op is Op.MOV and i.dst.reg == Reg(File.TEX, 2)]
    assert conv and conv[0].dst.fmt is formats.S9_NV


def test_texld_into_r_register_goes_through_the_texel_format():
    p = assign_formats(rg.shader("ps_2_0\ndcl t0\ndcl_2d s0\ntexld r0, t0, s0\nmov oC0, r0\n"), "r300",
                       {0: "A16B16G16R16F"})
    tex = [i for i in p.instrs if i.op is Op.TEXLD][0]
    assert tex.dst.reg.file is File.SCRATCH and tex.dst.fmt is formats.FP16
    mov = [i for i in p.instrs if i.op is Op.MOV and i.dst.reg == Reg(File.TEMP, 0)][0]
    assert mov.dst.fmt is formats.FP24 and mov.srcs[0].reg == tex.dst.reg


def test_pp_only_in_ps20():
    text = "ps_2_0\ndef c0, 1, 1, 1, 1\nmul_pp r0, c0, c0\nmul r1, c0, c0\nadd r0, r0, r1\nmov oC0, r0\n"
    p = assign_formats(rg.shader(text), "nv30")
    fm = [i.dst.fmt for i in p.instrs if i.op is Op.MUL]
    assert fm == [formats.FP16, formats.FP32_FTZ]


def test_inputs_loaded_through_conversions():
    p = assign_formats(rg.shader("ps_1_1\ndef c0, 1, 1, 1, 1\nmul r0, v0, c0\n"), "nv20")
    loads = [i for i in p.instrs if i.attr("unit") == "load"]
    v = [i for i in loads if i.srcs[0].reg == Reg(File.INPUT, 0)][0]
    assert v.dst.sat and v.dst.fmt is formats.UNORM8
    assert {i.op for i in loads if i.srcs[0].reg == Reg(File.CONST, 0)} == {Op.MAX}
    arith = [i for i in p.instrs if i.op is Op.MUL][0]
    assert all(s.reg.file is File.SCRATCH for s in arith.srcs)


def test_check_program_rejects_structural_errors():
    bad = Program("ps", (2, 0), (Bundle((Instr(Op.MOV, Dst(Reg(File.CONST, 0)), (Src(Reg(File.TEMP, 0)),)),)),))
    with pytest.raises(rg.ShaderValidationError, match="read-only"):
        check_program(bad)
    two = Program("ps", (2, 0), (Bundle((Instr(Op.MOV, Dst(Reg(File.TEMP, 0), "x"), (Src(Reg(File.TEMP, 1)),)),
                                         Instr(Op.MOV, Dst(Reg(File.TEMP, 0), "xy"), (Src(Reg(File.TEMP, 1)),)))),))
    with pytest.raises(rg.ShaderValidationError, match="two instructions"):
        check_program(two)
    lit = Program("ps", (2, 0), (Bundle((Instr(Op.MOV, Dst(Reg(File.TEMP, 0)), (Src(Reg(File.LITERAL, 3)),)),)),))
    with pytest.raises(rg.ShaderValidationError, match="literal"):
        check_program(lit)
    tex = Program("ps", (2, 0), (Bundle((Instr(Op.TEXLD, Dst(Reg(File.TEMP, 0)), (Src(Reg(File.TEXCOORD, 0)),),
                                               attrs(sampler=0, project="sideways")),)),))
    with pytest.raises(rg.ShaderValidationError, match="project"):
        check_program(tex)
    ok = Program("ps", (2, 0), (Bundle((Instr(Op.MOV, Dst(Reg(File.TEMP, 0)), (Src(Reg(File.TEMP, 1)),)),)),))
    with pytest.raises(rg.ShaderValidationError, match="no format"):
        check_program(ok, assigned=True)
