"""Benchmark: ns per value of the executors' rounding path on 256-element float64 tiles, per format.

The executors (``exec/_fast_kernel.py``) round each written tile with
``retrogpu.formats.kernels.quantize_inplace(buf, row)`` from njit code, and single values with
``quantize_scalar(x, row)``. This drives both from an njit loop over one 256-element tile (the
executor's ``TILE``), refilled from a source tile before each call; the refill alone is timed too
and subtracted. Best of ``--repeat`` runs, variants interleaved.

``--baseline REV`` (default: the commit before the tile speed-up) also loads ``formats/kernels.py``
and ``formats/base.py`` of that git revision into a temporary package and times them in the same
run, so "before" and "after" are side by side. Every result is checked bit for bit against
``fmt._reference_quantize`` (numpy).

Data per format: fixed point, uniform over [min - 0.1, max + 0.1]; floats, log-uniform magnitudes
1e-3 .. 1e3 with random signs (ordinary shader values); ``--nan`` mixes in 1 % NaN.

Usage::

    python bench/rounding_tile.py
    python bench/rounding_tile.py --baseline none      # current kernels only
"""

from __future__ import annotations

import argparse
import importlib.util
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
from numba import njit

from retrogpu.formats import ALL, FixedFormat, kernels

TILE = 256
BASELINE = "2d94239"  # formats: tie_window (before the tile speed-up)


def load_baseline(rev: str):
    """formats/{base,kernels}.py of git revision ``rev`` as a temporary package; its kernels module."""
    root = pathlib.Path(__file__).resolve().parent.parent
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="rg_baseline_"))
    pkg = tmp / "rg_baseline"
    pkg.mkdir()
    errors = "class FormatError(Exception):\n    pass\n"
    (pkg / "__init__.py").write_text("")
    (tmp / "rg_errors.py").write_text(errors)
    for name in ("base.py", "kernels.py"):
        src = subprocess.run(["git", "show", f"{rev}:retrogpu/formats/{name}"], cwd=root, check=True,
                             capture_output=True, text=True).stdout
        (pkg / name).write_text(src.replace("from ..errors import", "from rg_errors import"))
    sys.path.insert(0, str(tmp))
    spec = importlib.util.spec_from_file_location("rg_baseline.kernels", pkg / "kernels.py",
                                                  submodule_search_locations=None)
    importlib.import_module("rg_baseline")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["rg_baseline.kernels"] = mod
    spec.loader.exec_module(mod)
    return mod


def make_drivers(k):
    qi, qs = k.quantize_inplace, k.quantize_scalar

    @njit
    def tile(src, buf, row, reps):
        for _ in range(reps):
            for i in range(src.shape[0]):
                buf[i] = src[i]
            qi(buf, row)

    @njit
    def scalar(src, buf, row, reps):
        for _ in range(reps):
            for i in range(src.shape[0]):
                buf[i] = qs(src[i], row)

    return tile, scalar


@njit
def copy_only(src, buf, reps):
    for _ in range(reps):
        for i in range(src.shape[0]):
            buf[i] = src[i]
        buf[0] += 0.0


def tile_data(fmt, rng, nan):
    if isinstance(fmt, FixedFormat):
        x = rng.uniform(fmt.min_value - 0.1, fmt.max_value + 0.1, TILE)
    else:
        x = np.exp(rng.uniform(np.log(1e-3), np.log(1e3), TILE)) * rng.choice([-1.0, 1.0], TILE)
    if nan:
        x[rng.random(TILE) < 0.01] = np.nan
    return x


def timed(fn, args, repeat):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=20000, help="tile calls per timing")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--baseline", default=BASELINE, help="git revision to compare with, or 'none'")
    ap.add_argument("--nan", action="store_true", help="1 %% NaN in every tile")
    ap.add_argument("--formats", default=",".join(ALL), help="comma-separated names (default: all)")
    args = ap.parse_args(argv)
    variants = {"now": make_drivers(kernels)}
    if args.baseline != "none":
        variants["before"] = make_drivers(load_baseline(args.baseline))
    rng = np.random.default_rng(7)
    buf = np.empty(TILE)
    n = args.reps * TILE
    ok = True
    print(f"ns per value, {TILE}-element float64 tiles, 1 thread, best of {args.repeat} "
          f"(tile refill subtracted){'; 1 % NaN' if args.nan else ''}")
    head = f"{'format':11}"
    for v in variants:
        head += f" {'inplace ' + v:>15} {'scalar ' + v:>14}"
    if "before" in variants:
        head += f" {'inplace x':>10}"
    print(head + "  bit-exact")
    for name in args.formats.split(","):
        fmt = ALL[name]
        src = tile_data(fmt, rng, args.nan)
        row = fmt.kernel_row()
        ref = fmt._reference_quantize(src)
        exact = True
        for tile, scalar in variants.values():  # compile / warm up, and check the bits
            for fn in (tile, scalar):
                buf[:] = 0.0
                fn(src, buf, row, 1)
                exact &= np.array_equal(buf.view(np.uint64), ref.view(np.uint64))
        ok &= exact
        copy_only(src, buf, 1)
        res = {}
        t_copy = timed(copy_only, (src, buf, args.reps), args.repeat)
        for v, (tile, scalar) in variants.items():
            res[v] = [(timed(fn, (src, buf, row, args.reps), args.repeat) - t_copy) / n * 1e9
                      for fn in (tile, scalar)]
        line = f"{name:11}"
        for v in variants:
            line += f" {res[v][0]:15.2f} {res[v][1]:14.2f}"
        if "before" in variants:
            line += f" {res['before'][0] / res['now'][0]:9.1f}x"
        print(line + f"  {'yes' if exact else 'NO'}")
    print(f"(tile refill alone: {t_copy / n * 1e9:.2f} ns/value)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
