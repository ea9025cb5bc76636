"""Every row of the opcode table parses at its minimum and maximum version and is rejected outside.

Each row gets a small listing that uses it (the body below, written per instruction from the
reference pages), wrapped in a prelude that makes it valid for the version family. Outside its
range the same listing must fail on the line of the instruction, with rule
``instruction-version`` (or ``operand-count`` where another row of the mnemonic takes other
operands). The bytecode side is checked too: the listing's tokens decode back to the same row.
"""

import pytest

import retrogpu
from retrogpu.asm import tables as T
from retrogpu.asm.bytecode import decode
from retrogpu.ir.check import check_program

# bodies: '@' marks the line of the instruction under test
BODY_1X = {
    "def": ["@def c0, 1, 0, 0, 1", "mov r0, c0"],
    "phase": ["texld r1, t1", "@phase", "mov r0, r1"],
    "nop": ["@nop", "mov r0, v0"],
    "mov": ["@mov r0, v0"],
    "add": ["@add r0, v0, v1"], "sub": ["@sub r0, v0, v1"], "mul": ["@mul r0, v0, v1"],
    "dp3": ["@dp3 r0, v0, v1"], "dp4": ["@dp4 r0, v0, v1"],
    "mad": ["@mad r0, v0, v1, c0"], "lrp": ["@lrp r0, v0, v1, c0"], "cmp": ["@cmp r0, v0, v1, c0"],
    "cnd": ["mov r0, v0", "@cnd r0, r0.a, v0, v1"],
    "bem": ["texld r1, t1", "@bem r2.xy, r1, r1", "phase", "mov r0, r2.x"],
    "tex": ["@tex t0", "mov r0, t0"],
    "texld": ["@texld r0, t0"],
    "texcoord": ["@texcoord t0", "mov r0, t0"],
    "texcrd": ["@texcrd r0, t0"],
    "texkill": ["@texkill t0", "mov r0, v0"],
    "texdepth": ["texcrd r5.xy, t0", "@texdepth r5", "mov r0, v0"],
    "texbem": ["tex t0", "@texbem t1, t0", "mov r0, t1"],
    "texbeml": ["tex t0", "@texbeml t1, t0", "mov r0, t1"],
    "texreg2ar": ["tex t0", "@texreg2ar t1, t0", "mov r0, t1"],
    "texreg2gb": ["tex t0", "@texreg2gb t1, t0", "mov r0, t1"],
    "texreg2rgb": ["tex t0", "@texreg2rgb t1, t0", "mov r0, t1"],
    "texm3x2pad": ["tex t0", "@texm3x2pad t1, t0", "texm3x2tex t2, t0", "mov r0, t2"],
    "texm3x2tex": ["tex t0", "texm3x2pad t1, t0", "@texm3x2tex t2, t0", "mov r0, t2"],
    "texm3x2depth": ["tex t0", "texm3x2pad t1, t0", "@texm3x2depth t2, t0", "mov r0, t0"],
    "texm3x3pad": ["tex t0", "@texm3x3pad t1, t0", "texm3x3pad t2, t0", "texm3x3tex t3, t0",
                   "mov r0, t3"],
    "texm3x3tex": ["tex t0", "texm3x3pad t1, t0", "texm3x3pad t2, t0", "@texm3x3tex t3, t0",
                   "mov r0, t3"],
    "texm3x3": ["tex t0", "texm3x3pad t1, t0", "texm3x3pad t2, t0", "@texm3x3 t3, t0", "mov r0, t3"],
    "texm3x3spec": ["tex t0", "texm3x3pad t1, t0", "texm3x3pad t2, t0", "@texm3x3spec t3, t0, c0",
                    "mov r0, t3"],
    "texm3x3vspec": ["tex t0", "texm3x3pad t1, t0", "texm3x3pad t2, t0", "@texm3x3vspec t3, t0",
                     "mov r0, t3"],
    "texdp3": ["tex t0", "@texdp3 t1, t0", "mov r0, t1"],
    "texdp3tex": ["tex t0", "@texdp3tex t1, t0", "mov r0, t1"],
}

BODY_20 = {
    "def": ["@def c9, 1, 0, 0, 1"],
    "dcl": ["@dcl t1"],
    "nop": ["@nop"],
    "mov": ["@mov r0, v0"],
    "add": ["@add r0, v0, c0"], "sub": ["@sub r0, v0, c0"], "mul": ["@mul r0, v0, c0"],
    "dp3": ["@dp3 r0, v0, c0"], "dp4": ["@dp4 r0, v0, c0"], "min": ["@min r0, v0, c0"],
    "max": ["@max r0, v0, c0"],
    "mad": ["@mad r0, v0, c0, c1"], "lrp": ["@lrp r0, v0, c0, c1"], "cmp": ["@cmp r0, v0, c0, c1"],
    "cnd": ["@cnd r0, v0, c0, c1"],
    "bem": ["@bem r0.xy, v0, c0"],
    "dp2add": ["@dp2add r0, v0, c0, c1.x"],
    "rcp": ["@rcp r0, c0.x"], "rsq": ["@rsq r0, c0.x"], "exp": ["@exp r0, c0.x"],
    "log": ["@log r0, c0.x"], "frc": ["@frc r0, v0"], "abs": ["@abs r0, v0"],
    "nrm": ["@nrm r0, v0"],
    "pow": ["@pow r0, c0.x, c1.y"],
    "crs": ["@crs r0.xyz, v0, c0"],
    "sincos": ["@sincos r0.xy, c2.x, c0, c1"],
    "m3x2": ["@m3x2 r0.xy, v0, c0"], "m3x3": ["@m3x3 r0.xyz, v0, c0"], "m3x4": ["@m3x4 r0, v0, c0"],
    "m4x3": ["@m4x3 r0.xyz, v0, c0"], "m4x4": ["@m4x4 r0, v0, c0"],
    "texld": ["@texld r0, t0, s0"], "texldp": ["@texldp r0, t0, s0"], "texldb": ["@texldb r0, t0, s0"],
    "texkill": ["@texkill t0"],
    "phase": ["@phase"],
}


def _body(row, version):
    if version >= T.V20 and row.mnemonic in BODY_20:
        return BODY_20[row.mnemonic]
    return BODY_1X.get(row.mnemonic) or BODY_20[row.mnemonic]


def listing(row, version):
    """(text, line of the instruction under test) for ``row`` written for ``version``."""
    body = _body(row, version)
    if version >= T.V20:
        pre = ["dcl t0", "dcl v0", "dcl_2d s0"]
        post = ["mov r11, v0", "mov oC0, r11"]
    else:
        pre, post = [], ([] if any("r0" in ln.split(",")[0] for ln in body) else ["mov r0, v0"])
    lines = [T.vname(version)] + pre + [ln.lstrip("@") for ln in body] + post
    target = 1 + len(pre) + [i for i, ln in enumerate(body) if ln.startswith("@")][0] + 1
    return "\n".join(lines) + "\n", target


def target_line(row):
    body = _body(row, row.min_version)
    return [ln for ln in body if ln.startswith("@")][0][1:]


@pytest.mark.parametrize("row", T.ROWS, ids=[f"{r.mnemonic}-{r.min_version}" for r in T.ROWS])
def test_row_parses_at_min_and_max_version(row):
    for v in {row.min_version, row.max_version}:
        text, line = listing(row, v)
        program = retrogpu.shader(text)
        check_program(program)
        ins = program.source.instructions[line - 2]
        assert ins.row is row
        assert [i for i in program.instrs if i.origin == line - 2] or row.kind in ("decl", "nop", "phase")
        # the token stream carries the same row
        assert decode(program.to_bytecode()).instructions[line - 2].row is row


@pytest.mark.parametrize("row", T.ROWS, ids=[f"{r.mnemonic}-{r.min_version}" for r in T.ROWS])
def test_row_is_rejected_outside_its_versions(row):
    outside = [v for v in T.VERSIONS if not row.allows(v)]
    for v in outside:
        text, line = f"{T.vname(v)}\n{target_line(row)}\n", 2
        with pytest.raises(retrogpu.ShaderSyntaxError) as e:
            retrogpu.shader(text)
        other = T.row_for(row.mnemonic, v)
        expected = "operand-count" if other is not None else "instruction-version"
        assert (e.value.rule, e.value.line) == (expected, line), str(e.value)
        if other is None:
            assert T.vname(row.min_version) in e.value.legal


def test_rows_are_unique_per_version():
    for v in T.VERSIONS:
        seen = set()
        for r in T.ROWS:
            if r.allows(v):
                assert r.mnemonic not in seen or r.control, r
                assert (r.opcode, r.control) not in {(x.opcode, x.control) for x in T.ROWS
                                                     if x is not r and x.allows(v)}
                seen.add(r.mnemonic)


def test_opcode_numbers_match_the_spec_list():
    # semantics notes §4.6 (decimal opcodes)
    spec = {"nop": 0, "mov": 1, "add": 2, "sub": 3, "mad": 4, "mul": 5, "rcp": 6, "rsq": 7, "dp3": 8,
            "dp4": 9, "min": 10, "max": 11, "exp": 14, "log": 15, "lrp": 18, "frc": 19, "m4x4": 20,
            "m4x3": 21, "m3x4": 22, "m3x3": 23, "m3x2": 24, "dcl": 31, "pow": 32, "crs": 33,
            "abs": 35, "nrm": 36, "sincos": 37, "texcoord": 64, "texcrd": 64, "texkill": 65,
            "tex": 66, "texld": 66, "texldp": 66, "texldb": 66, "texbem": 67, "texbeml": 68,
            "texreg2ar": 69, "texreg2gb": 70, "texm3x2pad": 71, "texm3x2tex": 72, "texm3x3pad": 73,
            "texm3x3tex": 74, "texm3x3spec": 76, "texm3x3vspec": 77, "cnd": 80, "def": 81,
            "texreg2rgb": 82, "texdp3tex": 83, "texm3x2depth": 84, "texdp3": 85, "texm3x3": 86,
            "texdepth": 87, "cmp": 88, "bem": 89, "dp2add": 90, "phase": 0xFFFD}
    assert {r.mnemonic: r.opcode for r in T.ROWS} == spec
