"""`retrogpu.io` works in a process where numba cannot be imported."""

import subprocess
import sys

CODE = r"""
import sys, tempfile, pathlib
sys.modules['numba'] = None  # any 'import numba' now raises ImportError
import numpy as np
from retrogpu import io
d = pathlib.Path(tempfile.mkdtemp())
a = np.full((3, 9, 3), 0.75, np.float32)
for ext in ('.hdr', '.pfm', '.exr', '.png'):
    io.write_image(d / ('x' + ext), a)
    io.read_image(d / ('x' + ext))
print('ok', 'numba' in sys.modules and sys.modules['numba'] is not None)
"""


def test_io_without_numba():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok False"
