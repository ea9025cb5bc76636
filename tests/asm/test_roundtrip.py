"""Round trips for generated programs of every version: text -> IR -> bytecode -> IR -> text.

``retrogpu.testing.programs(version)`` draws canonical listings; each must pass validation, and
the trip through the token stream must give the same listing and an equal lowered Program.
"""

import numpy as np
import pytest
from hypothesis import given

import retrogpu
from retrogpu.ir.check import check_program
from retrogpu.ir.ops import Op
from retrogpu.ir.program import File
from retrogpu.testing import programs

VERSIONS = [(1, 1), (1, 2), (1, 3), (1, 4), (2, 0)]


@pytest.mark.parametrize("version", VERSIONS, ids=lambda v: f"ps_{v[0]}_{v[1]}")
@given(data=__import__("hypothesis").strategies.data())
def test_text_ir_bytecode_ir_text_is_identity(version, data):
    text = data.draw(programs(version, kill=True, transcendentals=True, dims=("2d", "cube", "volume")))
    p1 = retrogpu.shader(text)
    check_program(p1)        # the IR's own structural rules hold for every lowering
    words = p1.to_bytecode()
    assert words.dtype == np.uint32 and words[0] == 0xFFFF0000 | version[0] << 8 | version[1]
    assert words[-1] == 0x0000FFFF
    p2 = retrogpu.shader(words)
    assert p2 == p1
    assert p2.to_text() == text
    assert retrogpu.shader(words.astype("<u4").tobytes()).to_text() == text


@pytest.mark.parametrize("version", VERSIONS, ids=lambda v: f"ps_{v[0]}_{v[1]}")
@given(data=__import__("hypothesis").strategies.data())
def test_default_programs_use_2d_samplers_0_to_3_and_bounded_ops(version, data):
    p = retrogpu.shader(data.draw(programs(version)))
    bounded = {Op.MOV, Op.ADD, Op.SUB, Op.MUL, Op.MAD, Op.LRP, Op.MIN, Op.MAX, Op.CMP, Op.CND,
               Op.FRC, Op.ABS, Op.DIVZ, Op.DP2ADD, Op.DP3, Op.DP4, Op.CRS, Op.TEXLD, Op.TEXKILL}
    for ins in p.instrs:
        assert ins.op in bounded
        if ins.op is Op.TEXLD:
            assert 0 <= ins.attr("sampler") <= 3
            assert ins.attr("dim") in ("2d", "auto")
        assert ins.op is not Op.TEXKILL
    assert all(s.dim == "2d" for s in p.samplers)
    for _, values in p.constants:
        assert all(np.isfinite(values)) and max(abs(x) for x in values) <= 2


@pytest.mark.parametrize("version", VERSIONS, ids=lambda v: f"ps_{v[0]}_{v[1]}")
@given(data=__import__("hypothesis").strategies.data())
def test_programs_without_textures_have_no_texture_ops(version, data):
    p = retrogpu.shader(data.draw(programs(version, textures=False)))
    assert not any(i.op in (Op.TEXLD, Op.TEXKILL) for i in p.instrs)
    assert not p.regs(File.TEX)


@given(data=__import__("hypothesis").strategies.data())
def test_bump_false_leaves_out_the_bump_environment(data):
    version = data.draw(__import__("hypothesis").strategies.sampled_from(VERSIONS[:3]))
    p = retrogpu.shader(data.draw(programs(version, bump=False)))
    assert not p.regs(File.STATE)
