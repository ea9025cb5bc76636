"""``retrogpu asm FILE -o OUT`` and ``retrogpu disasm FILE``."""

from pathlib import Path

import numpy as np

from retrogpu.cli import main

FIXTURE = Path(__file__).parent / "fixtures" / "slide13.psh"
SLIDE13_WORDS = [0xFFFF0101, 0x42, 0xB00F0000, 0x47, 0xB00F0001, 0xB0E40000, 0x48, 0xB00F0002,
                 0xB0E40000, 0x01, 0x800F0000, 0xB0E40002, 0xFFFF]


def test_asm_writes_little_endian_dwords_and_disasm_prints_canonical_text(tmp_path, capsys):
    out = tmp_path / "slide13.pso"
    assert main(["asm", str(FIXTURE), "-o", str(out)]) == 0
    assert np.frombuffer(out.read_bytes(), dtype="<u4").tolist() == SLIDE13_WORDS
    assert "13 DWORDs" in capsys.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == ["slide13.pso"]   # no temporary left behind
    assert main(["disasm", str(out)]) == 0
    assert capsys.readouterr().out == "ps_1_1\ntex t0\ntexm3x2pad t1, t0\ntexm3x2tex t2, t0\nmov r0, t2\n"
    listing = tmp_path / "back.psh"
    assert main(["disasm", str(out), "-o", str(listing)]) == 0
    assert listing.read_text().startswith("ps_1_1\ntex t0\n")


def test_errors_exit_1_with_file_line_col(tmp_path, capsys):
    bad = tmp_path / "bad.psh"
    bad.write_text("ps_1_1\nmov r0, c8\n")
    assert main(["asm", str(bad), "-o", str(tmp_path / "x.pso")]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:2:9: c8 is beyond the 8 c# registers of ps_1_1 (c0-c7)" in err
    assert not (tmp_path / "x.pso").exists()
    words = tmp_path / "bad.pso"
    words.write_bytes(np.array([0xFFFF0101, 0x42], dtype="<u4").tobytes())
    assert main(["disasm", str(words)]) == 1
    assert "bad.pso:2:2: tex: token stream ends inside the instruction" in capsys.readouterr().err
    assert main(["disasm", str(tmp_path / "missing.pso")]) == 1
    assert "cannot read" in capsys.readouterr().err


def test_disasm_no_validate_prints_what_the_tokens_say(tmp_path, capsys):
    f = tmp_path / "abs.pso"
    f.write_bytes(np.array([0xFFFF0200, 0x0200001F, 0x80000000, 0x900F0000, 0x02000001, 0x800F0800,
                            0x9BE40000, 0xFFFF], dtype="<u4").tobytes())
    assert main(["disasm", str(f)]) == 1
    capsys.readouterr()
    assert main(["disasm", "--no-validate", str(f)]) == 0
    assert capsys.readouterr().out == "ps_2_0\ndcl v0\nmov oC0, v0_abs\n"
