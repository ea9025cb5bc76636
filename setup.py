"""Package list for setuptools (the metadata is in pyproject.toml).

``programs/`` lives at the repository root (docs/architecture.md) and is installed as the package
``retrogpu.programs``, so that ``retrogpu demo`` finds every technique and its listings after a
plain ``pip install .``. Technique folders need no ``__init__.py`` (namespace packages).
"""

from setuptools import find_namespace_packages, setup

_SKIP = ["*__pycache__*", "*.egg-info*"]

packages = find_namespace_packages(include=["retrogpu", "retrogpu.*"], exclude=_SKIP)
packages += ["retrogpu.programs"] + [
    "retrogpu.programs." + p for p in find_namespace_packages(where="programs", exclude=_SKIP)]

setup(packages=packages, package_dir={"retrogpu.programs": "programs"})
