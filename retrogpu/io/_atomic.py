"""Atomic file writes: a temporary file in the destination folder, then ``os.replace``."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import ImageFileError


def atomic_write(path, writer, overwrite: bool = False) -> Path:
    """Write ``path`` atomically.

    ``writer`` is either bytes, or a callable taking the temporary path and writing the file
    there. An existing ``path`` raises `ImageFileError` unless ``overwrite`` is true. Readers
    never see a half-written file: the data goes to a temporary file in the same folder, which
    then replaces ``path`` in one ``os.replace``.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise ImageFileError(path, "file exists (pass overwrite=True to replace it)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ImageFileError(path, f"folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if callable(writer):
            os.close(fd)
            fd = -1
            writer(tmp)
        else:
            with os.fdopen(fd, "wb") as fh:
                fd = -1
                fh.write(writer)
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except ImageFileError:
        _cleanup(fd, tmp)
        raise
    except OSError as exc:
        _cleanup(fd, tmp)
        raise ImageFileError(path, f"cannot write: {exc}") from exc
    except BaseException:
        _cleanup(fd, tmp)
        raise
    return path


def _cleanup(fd, tmp):
    if fd >= 0:
        try:
            os.close(fd)
        except OSError:
            pass
    try:
        os.unlink(tmp)
    except OSError:
        pass


def read_bytes(path) -> bytes:
    """The whole file, or `ImageFileError` naming it."""
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise ImageFileError(path, f"cannot read: {exc.strerror or exc}") from exc
