"""numba's cache sees only the defining file's stamp; _jitcache.refresh makes dependencies count."""

import os

from retrogpu import _jitcache


def test_refresh_makes_the_module_newer_than_its_dependencies(tmp_path):
    mod, dep = tmp_path / "kernel.py", tmp_path / "dep.py"
    mod.write_text("x = 1\n")
    dep.write_text("y = 2\n")
    os.utime(mod, ns=(1_000_000_000, 1_000_000_000))
    os.utime(dep, ns=(2_000_000_000, 2_000_000_000))
    _jitcache.refresh(str(mod), str(dep))
    assert os.stat(mod).st_mtime_ns >= os.stat(dep).st_mtime_ns
    assert mod.read_text() == "x = 1\n"          # contents untouched


def test_refresh_leaves_a_newer_module_alone(tmp_path):
    mod, dep = tmp_path / "kernel.py", tmp_path / "dep.py"
    mod.write_text("x = 1\n")
    dep.write_text("y = 2\n")
    os.utime(dep, ns=(1_000_000_000, 1_000_000_000))
    os.utime(mod, ns=(3_000_000_000, 3_000_000_000))
    _jitcache.refresh(str(mod), str(dep))
    assert os.stat(mod).st_mtime_ns == 3_000_000_000


def test_refresh_ignores_missing_files(tmp_path):
    _jitcache.refresh(str(tmp_path / "nope.py"), str(tmp_path / "also-nope.py"))
