"""Find and load techniques: ``programs/<name>/technique.py``.

``programs/`` sits at the repository root and is installed as the package ``retrogpu.programs``
(see pyproject.toml / setup.py). In a source checkout the folder is found next to the package.
Each technique module is loaded from its file, so a folder needs no ``__init__.py``.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
from pathlib import Path
from types import ModuleType

from ..errors import Error

#: What every technique module must define (docs/internals.md, "Techniques").
REQUIRED = ("NAME", "TITLE", "PROFILE", "EXPOSURES", "run", "ideal")


class TechniqueError(Error, LookupError):
    """A technique is unknown or its ``technique.py`` breaks the contract."""


def programs_root() -> Path:
    """The folder holding the technique folders (installed package data or the checkout's)."""
    spec = importlib.util.find_spec("retrogpu.programs")
    if spec is not None and spec.submodule_search_locations:
        for loc in spec.submodule_search_locations:
            if Path(loc).is_dir():
                return Path(loc)
    here = Path(__file__).resolve().parent.parent.parent / "programs"
    if here.is_dir():
        return here
    raise TechniqueError("cannot find the programs folder (neither retrogpu.programs nor ./programs)")


def names() -> list[str]:
    """Names of every technique folder (those holding a ``technique.py``), sorted."""
    root = programs_root()
    return sorted(p.parent.name for p in root.glob("*/technique.py") if not p.parent.name.startswith("_"))


_CACHE: dict[str, ModuleType] = {}


def _resolve(name_or_path) -> Path:
    s = str(name_or_path).rstrip("/\\")
    p = Path(s)
    if p.is_dir() and (p / "technique.py").is_file():
        return p.resolve()
    # "programs/dx9_x" or "dx9_x": look it up by its last component
    folder = programs_root() / p.name
    if (folder / "technique.py").is_file():
        return folder
    known = ", ".join(names()) or "none"
    raise TechniqueError(f"no technique {s!r} (known: {known})")


def load(name_or_path) -> ModuleType:
    """Import one technique by name (``"dx9_encodings"``) or folder path (``programs/dx9_encodings``).

    Raises
    ------
    TechniqueError
        If the folder has no ``technique.py`` or the module lacks a required name.
    """
    folder = _resolve(name_or_path)
    key = str(folder)
    if key in _CACHE:
        return _CACHE[key]
    modname = f"retrogpu.programs.{folder.name}.technique"
    spec = importlib.util.spec_from_file_location(modname, folder / "technique.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    try:
        spec.loader.exec_module(module)
    except Exception:
        sys.modules.pop(modname, None)
        raise
    missing = [n for n in REQUIRED if not hasattr(module, n)]
    if missing:
        raise TechniqueError(f"{folder / 'technique.py'} does not define {', '.join(missing)}")
    _CACHE[key] = module
    return module


def accepts(func, keyword: str) -> bool:
    """Whether ``func`` takes the keyword argument ``keyword`` (optional extensions of the contract)."""
    try:
        params = inspect.signature(func).parameters
    except (TypeError, ValueError):
        return False
    return keyword in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
