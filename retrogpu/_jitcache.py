"""Keep numba's on-disk cache honest across modules.

Quirk: numba's cache (``cache=True``) checks only the stamp (mtime, size) of the file that defines
a function (numba docs, "Notes on Caching": functions are not recompiled when a function or
global they use changes in another file). Our kernels call njit code and read constants from
other modules, so an edit to ``formats/kernels.py`` would otherwise leave a stale executor
kernel on disk. ``refresh`` gives the defining file a newer mtime than its dependencies, which
makes numba's own stamp check see a change and recompile.
"""

from __future__ import annotations

import os


def refresh(module_file: str, *dependencies: str) -> None:
    """Make ``module_file`` at least as new as every file in ``dependencies`` (numba recompiles)."""
    try:
        own = os.stat(module_file).st_mtime_ns
        newest = max(os.stat(d).st_mtime_ns for d in dependencies)
        if newest > own:
            os.utime(module_file, ns=(newest, newest))
    except OSError:
        pass  # a read-only install cannot have been edited: nothing can be stale
