"""Image files by extension: Radiance ``.hdr``/``.pic``, OpenEXR ``.exr``, ``.pfm``, 8/16-bit ``.png``.

``read_image(path)`` returns float32 ``H x W x C`` (row 0 at the top): stored RGB for ``.hdr``
(not divided by EXPOSURE; `hdr.read_hdr` gives the exposure), half or float widened for
``.exr``, raw floats for ``.pfm``, code/255 or code/65535 for ``.png``.
``write_image(path, array, overwrite=False, **options)`` writes atomically (a temporary file in
the same folder, then ``os.replace``) and refuses to replace an existing file unless asked.
Malformed files raise `retrogpu.ImageFileError` naming the file and the defect.

This package imports neither numba nor the texture machinery.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ImageFileError
from . import exr, hdr, pfm, png
from .hdr import float_to_rgbe, read_hdr, rgbe_to_float, write_hdr

__all__ = ["read_image", "write_image", "read_hdr", "write_hdr", "float_to_rgbe", "rgbe_to_float",
           "hdr", "exr", "pfm", "png", "EXTENSIONS"]

EXTENSIONS = (".hdr", ".pic", ".exr", ".pfm", ".png")


def _ext(path):
    ext = Path(path).suffix.lower()
    if ext not in EXTENSIONS:
        raise ImageFileError(path, f"unknown image extension {ext or '(none)'!r}; use one of {EXTENSIONS}")
    return ext


def read_image(path):
    """Read an image file by extension into float32 ``H x W x C``.

    Raises
    ------
    ImageFileError
        Unknown extension, unreadable or malformed file.
    """
    ext = _ext(path)
    if ext in (".hdr", ".pic"):
        return hdr.read_hdr(path).pixels
    if ext == ".exr":
        return exr.read_exr(path)
    if ext == ".pfm":
        return pfm.read_pfm(path)[0]
    return png.read_png(path)


def write_image(path, array, overwrite=False, **options):
    """Write ``array`` to ``path`` by extension, atomically.

    Options: ``.hdr`` ``exposure=``, ``rle=``; ``.png`` ``bits=8|16``. ``.exr`` stores float16
    arrays as HALF and others as FLOAT.

    Returns
    -------
    pathlib.Path of the written file.
    """
    ext = _ext(path)
    if ext in (".hdr", ".pic"):
        return hdr.write_hdr(path, array, overwrite=overwrite, **options)
    if ext == ".exr":
        return exr.write_exr(path, array, overwrite=overwrite, **options)
    if ext == ".pfm":
        return pfm.write_pfm(path, array, overwrite=overwrite, **options)
    return png.write_png(path, array, overwrite=overwrite, **options)
