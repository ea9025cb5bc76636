"""The public facade: every name in ``retrogpu.__all__`` resolves, and nothing else public leaks."""

import importlib
import subprocess
import sys
import types

import retrogpu


def test_every_public_name_resolves():
    for name in retrogpu.__all__:
        assert getattr(retrogpu, name) is not None, name


def test_no_undeclared_public_names():
    for name in retrogpu.__all__:
        getattr(retrogpu, name)
    public = {n for n, v in vars(retrogpu).items()
              if not n.startswith("_") and not isinstance(v, types.ModuleType)}
    assert public <= set(retrogpu.__all__), public - set(retrogpu.__all__)


def test_errors_share_one_base():
    for name in ("FormatError", "ImageFileError", "ProfileError", "ShaderSyntaxError",
                 "ShaderValidationError", "DeviceError"):
        assert issubclass(getattr(retrogpu, name), retrogpu.Error)
    assert issubclass(retrogpu.ShaderSyntaxError, retrogpu.ShaderError)


def test_shader_error_message_has_file_line_col():
    err = retrogpu.ShaderSyntaxError("unknown instruction 'foo'", file="a.psh", line=3, col=5)
    assert str(err).startswith("a.psh:3:5: unknown instruction")
    assert (err.file, err.line, err.col) == ("a.psh", 3, 5)


def test_import_does_not_load_numba():
    code = "import sys, retrogpu; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_cli_lists_every_command():
    cli = importlib.import_module("retrogpu.cli")
    out = subprocess.run([sys.executable, "-m", "retrogpu", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    for name in cli.COMMANDS:
        assert name in out.stdout
