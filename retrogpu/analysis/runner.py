"""Run a technique and its ideal, measure, write the outputs: what ``demo`` and ``run`` share."""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path

from . import metrics, registry
from .result import TechniqueResult

COLUMNS = ("technique", "profile", "passes", "fetches/px", "bytes/texel",
           "err mean", "err p99", "err max", "run s")


@dataclass
class Row:
    """One line of the summary table."""

    name: str
    profile: str
    passes: int
    fetches_per_pixel: float
    bytes_per_texel: float
    error: metrics.DisplayError
    seconds: float

    def cells(self) -> list[str]:
        return [self.name, self.profile, str(self.passes), f"{self.fetches_per_pixel:.2f}",
                f"{self.bytes_per_texel:g}", f"{self.error.mean:.3f}", f"{self.error.p99:.2f}",
                f"{self.error.max:.2f}", f"{self.seconds:.2f}"]


def run_one(module, scene, *, precision=None, exposures=None, size=(256, 128), progress=None):
    """Run ``module.run`` (timed) and ``module.ideal``; return (result, ideal, Row)."""
    kwargs = {"size": tuple(size)}
    if precision is not None:
        kwargs["precision"] = precision
    if exposures is not None:
        kwargs["exposures"] = tuple(exposures)
    run_kwargs = dict(kwargs)
    if progress is not None and registry.accepts(module.run, "progress"):
        run_kwargs["progress"] = progress
    t0 = time.perf_counter()
    result: TechniqueResult = module.run(scene, **run_kwargs)
    seconds = time.perf_counter() - t0
    result.seconds = seconds
    result.name = result.name or module.NAME
    kwargs.pop("precision", None)
    ideal: TechniqueResult = module.ideal(scene, **kwargs)
    return result, ideal, rows_for(result, ideal)


def rows_for(result: TechniqueResult, ideal: TechniqueResult) -> list:
    """Summary rows of a result: one, or one per variant (``name/label``), each against ``ideal``."""
    if not result.variants:
        return [Row(result.name, result.profile, result.passes, result.fetches_per_pixel,
                    result.bytes_per_texel, metrics.compare(result, ideal), result.seconds)]
    rows = []
    for label, v in result.variants.items():
        secs = v.seconds or result.seconds / len(result.variants)
        rows.append(Row(f"{result.name}/{label}", v.profile or result.profile, v.passes,
                        v.fetches_per_pixel, v.bytes_per_texel, metrics.compare(v, ideal), secs))
    return rows


def exposure_tag(e: float) -> str:
    """A file-name-safe exposure label: 0.0625 → ``e0.0625``."""
    return "e" + f"{e:.6g}".replace("-", "m")


def write_outputs(result: TechniqueResult, out_dir, _folder=None, _stem=None) -> list[Path]:
    """Write the display PNGs (one per exposure) and the HDR targets (.exr and .hdr), replacing
    the files of an earlier run.

    Files go to ``out_dir/<name>/<name>[_<variant>]_e<exposure>.png`` and ``…_<target>.exr/.hdr``.
    """
    from .. import io as rio

    folder = _folder or Path(out_dir) / result.name
    stem = _stem or result.name
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for e, img in result.display.items():
        p = folder / f"{stem}_{exposure_tag(e)}.png"
        rio.write_image(p, img, overwrite=True)
        written.append(p)
    for name, img in result.hdr.items():
        for ext in (".exr", ".hdr"):
            p = folder / f"{stem}_{name}{ext}"
            rio.write_image(p, img, overwrite=True)
            written.append(p)
    for label, v in result.variants.items():
        written += write_outputs(v, out_dir, folder, f"{stem}_{label}")
    return written


def format_table(rows) -> str:
    """The summary as an aligned text table."""
    cells = [list(COLUMNS)] + [r.cells() for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(COLUMNS))]
    lines = []
    for k, c in enumerate(cells):
        lines.append("  ".join(s.ljust(w) if i < 2 else s.rjust(w) for i, (s, w) in enumerate(zip(c, widths))))
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def write_csv(rows, path) -> Path:
    """The summary as CSV (same columns as the table)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow(r.cells())
    return path
