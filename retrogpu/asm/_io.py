"""File helpers of the asm/disasm commands."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import ShaderError


def read_input(path: str):
    p = Path(path)
    try:
        return p.read_bytes(), str(p)
    except OSError as exc:
        raise ShaderError(f"cannot read: {exc.strerror or exc}", file=str(p), rule="file") from None


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary file next to ``path``, then rename it into place."""
    directory = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=directory)
    except OSError as exc:
        raise ShaderError(f"cannot write: {exc.strerror or exc}", file=str(path),
                          rule="file") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
