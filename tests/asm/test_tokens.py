"""Token streams written out by hand from the token layout (semantics notes §3.6, §4.6).

Every word below was composed field by field from the layout (opcode | control << 16 |
length << 24 | coissue << 30; parameter = 1 << 31 | type[2:0] << 28 | type[4:3] << 11 |
mask << 16 | result mods << 20 | shift << 24 | number; source swizzle << 16 | modifier << 24),
not produced by our encoder. Listings 2-4 are the word sequences of Wine's d3d8 cnd test
(dlls/d3d8/tests/visual.c, shader_code_11, shader_code_11_coissue, shader_code_14_coissue_2).
Each stream must decode to the expected canonical listing, re-encode to the same words, and the
listing must assemble to the same words.
"""

import numpy as np
import pytest

import retrogpu
from retrogpu.asm import bytecode

LISTINGS = {
    "slide13_ps_1_1": ([
        0xFFFF0101,
        0x00000042, 0xB00F0000,                          # tex t0
        0x00000047, 0xB00F0001, 0xB0E40000,              # texm3x2pad t1, t0
        0x00000048, 0xB00F0002, 0xB0E40000,              # texm3x2tex t2, t0
        0x00000001, 0x800F0000, 0xB0E40002,              # mov r0, t2
        0x0000FFFF,
    ], """ps_1_1
tex t0
texm3x2pad t1, t0
texm3x2tex t2, t0
mov r0, t2
"""),
    "wine_cnd_ps_1_1": ([
        0xFFFF0101,
        0x00000051, 0xA00F0000, 0x3F800000, 0x00000000, 0x00000000, 0x00000000,
        0x00000040, 0xB00F0000,
        0x00000001, 0x800F0000, 0xB0E40000,
        0x00000008, 0x800F0001, 0x80E40000, 0xA0E40000,
        0x00000001, 0x80080000, 0x80FF0001,
        0x00000050, 0x800F0000, 0x80FF0000, 0xA0E40001, 0xA0E40002,
        0x0000FFFF,
    ], """ps_1_1
def c0, 1, 0, 0, 0
texcoord t0
mov r0, t0
dp3 r1, r0, c0
mov r0.w, r1.w
cnd r0, r0.w, c1, c2
"""),
    "wine_cnd_coissue_ps_1_1": ([
        0xFFFF0101,
        0x00000051, 0xA00F0000, 0x3F800000, 0x00000000, 0x00000000, 0x00000000,
        0x00000051, 0xA00F0003, 0x3F000000, 0x3F000000, 0x3F000000, 0x00000000,
        0x00000040, 0xB00F0000,
        0x00000001, 0x800F0000, 0xB0E40000,
        0x00000003, 0x800F0000, 0x80E40000, 0xA0E40003,
        0x00000002, 0x800F0001, 0xA0E40000, 0xA0E40000,
        0x00000008, 0x800F0001, 0x80E40000, 0x80E40001,
        0x00000001, 0x80080000, 0x80FF0001,
        0x40000050, 0x80070000, 0x80FF0000, 0xA0E40001, 0xA0E40002,
        0x0000FFFF,
    ], """ps_1_1
def c0, 1, 0, 0, 0
def c3, 0.5, 0.5, 0.5, 0
texcoord t0
mov r0, t0
sub r0, r0, c3
add r1, c0, c0
dp3 r1, r0, r1
mov r0.w, r1.w
+cnd r0.xyz, r0.w, c1, c2
"""),
    "wine_cnd_coissue_ps_1_4": ([
        0xFFFF0104,
        0x00000051, 0xA00F0000, 0x00000000, 0x00000000, 0x00000000, 0x3F800000,
        0x00000040, 0x80070000, 0xB0E40000,
        0x00000001, 0x80080000, 0x80000000,
        0x00000001, 0x80070001, 0xA0FF0000,
        0x40000050, 0x80080001, 0x80FF0000, 0xA0E40001, 0xA0E40002,
        0x00000001, 0x80070000, 0x80FF0001,
        0x00000001, 0x80080000, 0xA0FF0000,
        0x0000FFFF,
    ], """ps_1_4
def c0, 0, 0, 0, 1
texcrd r0.xyz, t0
mov r0.w, r0.x
mov r1.xyz, c0.w
+cnd r1.w, r0.w, c1, c2
mov r0.xyz, r1.w
mov r0.w, c0.w
"""),
    "phases_ps_1_4": ([
        0xFFFF0104,
        0x00000051, 0xA00F0000, 0x3F000000, 0xBF000000, 0x3E800000, 0x3F800000,
        0x00000042, 0x800F0000, 0xB0A40000,              # texld r0, t0.xyz   (swizzle xyzz)
        0x00000040, 0x80070001, 0xBAF40001,              # texcrd r1.xyz, t1_dw.xyw (mod 10)
        0x00000059, 0x80030002, 0x80E40000, 0x80E40001,  # bem r2.xy, r0, r1
        0x0000FFFD,                                      # phase
        0x00000042, 0x800F0003, 0x89E40001,              # texld r3, r1_dz (mod 9)
        0x00000042, 0x800F0004, 0xBAF40002,              # texld r4, t2_dw.xyw
        0x00000005, 0x83070000, 0x88E40000, 0x90E40000,  # mul_x8 r0.xyz, -r0_x2, v0
        0x40000004, 0x8D180000, 0x85FF0003, 0xA0550000, 0x96FF0001,  # +mad_d8_sat r0.w, ...
        0x00000058, 0x8E070005, 0x80AA0004, 0x80E40004, 0x83E40001,  # cmp_d4 r5.xyz, ...
        0x0000FFFF,
    ], """ps_1_4
def c0, 0.5, -0.5, 0.25, 1
texld r0, t0.xyz
texcrd r1.xyz, t1_dw.xyw
bem r2.xy, r0, r1
phase
texld r3, r1_dz
texld r4, t2_dw.xyw
mul_x8 r0.xyz, -r0_x2, v0
+mad_d8_sat r0.w, -r3_bx2.w, c0.y, 1-v1.w
cmp_d4 r5.xyz, r4.z, r4, -r1_bias
"""),
    "texm3x3spec_ps_1_3": ([
        0xFFFF0103,
        0x00000042, 0xB00F0000,
        0x00000049, 0xB00F0001, 0xB4E40000,              # texm3x3pad t1, t0_bx2
        0x00000049, 0xB00F0002, 0xB4E40000,
        0x0000004C, 0xB00F0003, 0xB4E40000, 0xA0E40000,  # texm3x3spec t3, t0_bx2, c0
        0x00000001, 0x800F0000, 0xB0E40003,
        0x0000FFFF,
    ], """ps_1_3
tex t0
texm3x3pad t1, t0_bx2
texm3x3pad t2, t0_bx2
texm3x3spec t3, t0_bx2, c0
mov r0, t3
"""),
    "texbem_reg2_ps_1_2": ([
        0xFFFF0102,
        0x00000042, 0xB00F0000,
        0x00000043, 0xB00F0001, 0xB0E40000,              # texbem t1, t0
        0x00000045, 0xB00F0002, 0xB0E40001,              # texreg2ar t2, t1
        0x00000052, 0xB00F0003, 0xB4E40001,              # texreg2rgb t3, t1_bx2
        0x00000002, 0x8F0F0000, 0xB0E40002, 0xB0E40003,  # add_d2 r0, t2, t3
        0x00000005, 0x82170001, 0xB2E40002, 0xB1E40003,  # mul_x4_sat r1.xyz, t2_bias, -t3
        0x40000001, 0x81080001, 0xB0AA0003,              # +mov_x2 r1.w, t3.z
        0x00000009, 0x800F0000, 0x80E40001, 0xA0E40007,  # dp4 r0, r1, c7
        0x0000FFFF,
    ], """ps_1_2
tex t0
texbem t1, t0
texreg2ar t2, t1
texreg2rgb t3, t1_bx2
add_d2 r0, t2, t3
mul_x4_sat r1.xyz, t2_bias, -t3
+mov_x2 r1.w, t3.z
dp4 r0, r1, c7
"""),
    "depth_dp3tex_ps_1_3": ([
        0xFFFF0103,
        0x00000042, 0xB00F0000,
        0x00000053, 0xB00F0001, 0xB0E40000,              # texdp3tex t1, t0
        0x00000047, 0xB00F0002, 0xB0E40000,              # texm3x2pad t2, t0
        0x00000054, 0xB00F0003, 0xB0E40000,              # texm3x2depth t3, t0
        0x00000001, 0x800F0000, 0xB0E40001,
        0x0000FFFF,
    ], """ps_1_3
tex t0
texdp3tex t1, t0
texm3x2pad t2, t0
texm3x2depth t3, t0
mov r0, t1
"""),
    "kill_texcoord_ps_1_1": ([
        0xFFFF0101,
        0x00000040, 0xB00F0000,                          # texcoord t0
        0x00000041, 0xB00F0001,                          # texkill t1
        0x00000046, 0xB00F0002, 0xB0E40000,              # texreg2gb t2, t0
        0x00000044, 0xB00F0003, 0xB0E40000,              # texbeml t3, t0
        0x00000005, 0x800F0000, 0xB0E40002, 0xB0E40003,  # mul r0, t2, t3
        0x00000012, 0x800F0001, 0x90E40000, 0xB0E40002, 0x96E40001,  # lrp r1, v0, t2, 1-v1
        0x00000004, 0x800F0000, 0x84E40001, 0xB2E40003, 0x93E40000,  # mad r0, r1_bx2, t3_bias, -v0_bias
        0x0000FFFF,
    ], """ps_1_1
texcoord t0
texkill t1
texreg2gb t2, t0
texbeml t3, t0
mul r0, t2, t3
lrp r1, v0, t2, 1-v1
mad r0, r1_bx2, t3_bias, -v0_bias
"""),
    "everything_ps_2_0": ([
        0xFFFF0200,
        0x0200001F, 0x80000000, 0xB0430000,              # dcl_centroid t0.xy
        0x0200001F, 0x80000000, 0xB02F0001,              # dcl_pp t1
        0x0200001F, 0x80000000, 0x900F0000,              # dcl v0
        0x0200001F, 0x90000000, 0xA00F0800,              # dcl_2d s0
        0x0200001F, 0x98000000, 0xA00F0801,              # dcl_cube s1
        0x0200001F, 0xA0000000, 0xA00F0802,              # dcl_volume s2
        0x05000051, 0xA00F0000, 0x3F800000, 0x40000000, 0x3F000000, 0x00000000,
        0x05000051, 0xA00F0003, 0xB5D00D01, 0xB7B60B61, 0x3B2AAAAB, 0x39888889,  # D3DSINCOSCONST1
        0x05000051, 0xA00F0004, 0xBCAAAAAB, 0xBE000000, 0x3F800000, 0x3F000000,  # D3DSINCOSCONST2
        0x03000042, 0x800F0000, 0xB0E40000, 0xA0E40800,  # texld r0, t0, s0
        0x03010042, 0x802F0001, 0xB0E40001, 0xA0E40802,  # texldp_pp r1, t1, s2
        0x03020042, 0x800F0002, 0xB0E40001, 0xA0E40801,  # texldb r2, t1, s1
        0x01000041, 0x800F0000,                          # texkill r0
        0x02000006, 0x80010003, 0x80000000,              # rcp r3.x, r0.x
        0x02000007, 0x80020003, 0x80550000,              # rsq r3.y, r0.y
        0x0200000E, 0x80240003, 0xA0550000,              # exp_pp r3.z, c0.y
        0x0200000F, 0x80080003, 0x80FF0001,              # log r3.w, r1.w
        0x03000020, 0x80010004, 0x80000003, 0x81FF0003,  # pow r4.x, r3.x, -r3.w
        0x02000024, 0x80070005, 0x80E40002,              # nrm r5.xyz, r2
        0x04000025, 0x80030006, 0x80AA0003, 0xA0E40003, 0xA0E40004,  # sincos r6.xy, r3.z, c3, c4
        0x03000021, 0x80070007, 0x80E40005, 0x80C90002,  # crs r7.xyz, r5, r2.yzxw
        0x0400005A, 0x80010008, 0x80E40000, 0x80D20001, 0xA0AA0000,  # dp2add r8.x, r0, r1.zxyw, c0.z
        0x03000014, 0x800F0009, 0x80E40000, 0xA0E40008,  # m4x4 r9, r0, c8
        0x03000018, 0x8003000A, 0x80E40005, 0xA0E4000C,  # m3x2 r10.xy, r5, c12
        0x0300000A, 0x800F000B, 0x80E40009, 0x811B0000,  # min r11, r9, -r0.wzyx
        0x0300000B, 0x801F000B, 0x80E4000B, 0xA0000000,  # max_sat r11, r11, c0.x
        0x02000013, 0x800E0004, 0x80E4000B,              # frc r4.yzw, r11
        0x02000023, 0x800E0008, 0x81000007,              # abs r8.yzw, -r7.x
        0x04000058, 0x800F0000, 0x80E40008, 0x80E4000B, 0x80E40004,  # cmp r0, r8, r11, r4
        0x02000001, 0x800F0800, 0x80E40000,              # mov oC0, r0
        0x02000001, 0x800F0801, 0x80E40003,              # mov oC1, r3
        0x02000001, 0x900F0800, 0x80000004,              # mov oDepth, r4.x
        0x0000FFFF,
    ], """ps_2_0
dcl_centroid t0.xy
dcl_pp t1
dcl v0
dcl_2d s0
dcl_cube s1
dcl_volume s2
def c0, 1, 2, 0.5, 0
def c3, -1.5500992e-06, -2.170139e-05, 0.0026041667, 0.00026041668
def c4, -0.020833334, -0.125, 1, 0.5
texld r0, t0, s0
texldp_pp r1, t1, s2
texldb r2, t1, s1
texkill r0
rcp r3.x, r0.x
rsq r3.y, r0.y
exp_pp r3.z, c0.y
log r3.w, r1.w
pow r4.x, r3.x, -r3.w
nrm r5.xyz, r2
sincos r6.xy, r3.z, c3, c4
crs r7.xyz, r5, r2.yzxw
dp2add r8.x, r0, r1.zxyw, c0.z
m4x4 r9, r0, c8
m3x2 r10.xy, r5, c12
min r11, r9, -r0.wzyx
max_sat r11, r11, c0.x
frc r4.yzw, r11
abs r8.yzw, -r7.x
cmp r0, r8, r11, r4
mov oC0, r0
mov oC1, r3
mov oDepth, r4.x
"""),
}


@pytest.mark.parametrize("name", sorted(LISTINGS))
def test_hand_written_tokens_decode_and_reencode(name):
    words, text = LISTINGS[name]
    program = retrogpu.shader(np.array(words, dtype=np.uint32), filename=name)
    assert program.to_text() == text
    assert program.to_bytecode().tolist() == words
    # the assembler reproduces the hand-written words from the listing
    assert retrogpu.shader(text).to_bytecode().tolist() == words
    # bytes (little-endian) and plain lists read the same
    raw = np.array(words, dtype="<u4").tobytes()
    assert retrogpu.shader(raw) == program == retrogpu.shader(list(words))


def test_listings_cover_every_register_type_modifier_and_coissue():
    text = "".join(t for _, t in LISTINGS.values())
    for reg in (" r0", " v0", " c0", " t0", " s0", "oC0", "oDepth"):
        assert reg in text
    for mod in ("-r", "_bias", "-v0_bias", "_bx2", "-r3_bx2", "1-", "_x2", "-r0_x2", "_dz", "_dw"):
        assert mod in text
    for imod in ("_x2 ", "_x4", "_x8", "_d2", "_d4", "_d8", "_sat", "_pp", "_centroid"):
        assert imod in text
    for sw in (".x", ".y", ".z", ".w", ".xyz,", ".xyw", ".yzxw", ".zxyw", ".wzyx"):
        assert sw in text.replace("\n", ",")
    assert text.count("\n+") >= 4


def test_comment_tokens_are_skipped_ctab_included():
    words, text = LISTINGS["slide13_ps_1_1"]
    # comment token: opcode 0xFFFE, length 3 in bits 30:16, then 'CTAB' and two payload words
    ctab = [0x0003FFFE, 0x42415443, 0x0000001C, 0x00000000]
    with_comment = words[:1] + ctab + words[1:9] + [0x0000FFFE] + words[9:]
    assert retrogpu.shader(with_comment).to_text() == text


def test_abs_modifier_decodes_but_is_rejected_by_ps_2_0_validation():
    words = [0xFFFF0200,
             0x0200001F, 0x80000000, 0x900F0000,         # dcl v0
             0x02000001, 0x800F0800, 0x9BE40000,         # mov oC0, v0_abs (modifier 11)
             0x0000FFFF]
    src = bytecode.decode(words)
    assert src.instructions[1].srcs[0].mod == "abs"
    assert src.to_text() == "ps_2_0\ndcl v0\nmov oC0, v0_abs\n"
    assert src.to_bytecode().tolist() == words
    with pytest.raises(retrogpu.ShaderValidationError) as e:
        retrogpu.shader(words)
    assert e.value.rule == "source-modifier" and "ps_3_0" in e.value.message
    assert (e.value.line, e.value.col) == (3, 6)
    negated = words[:6] + [0x9CE40000] + words[7:]             # modifier 12: -abs
    assert bytecode.decode(negated).to_text() == "ps_2_0\ndcl v0\nmov oC0, -v0_abs\n"
    assert bytecode.encode(bytecode.decode(negated)).tolist() == negated


def test_ps_1_x_tokens_with_a_length_field_are_read_and_kept():
    words, text = LISTINGS["slide13_ps_1_1"]
    sized = [words[0], 0x01000042, 0xB00F0000, 0x02000047, 0xB00F0001, 0xB0E40000,
             0x02000048, 0xB00F0002, 0xB0E40000, 0x02000001, 0x800F0000, 0xB0E40002, 0x0000FFFF]
    p = retrogpu.shader(sized)
    assert p.to_text() == text and p.to_bytecode().tolist() == sized
    with pytest.raises(retrogpu.ShaderSyntaxError) as e:
        retrogpu.shader(sized[:3] + [0x03000047] + sized[4:])
    assert (e.value.line, e.value.col) == (3, 3) and "length field says 3" in e.value.message
