"""``retrogpu run programs/<name>``: one technique on a scene, with its error against the ideal."""

from __future__ import annotations

from pathlib import Path

from . import registry, runner
from .progress import Progress
from .scene import load_scene, parse_size


def add_arguments(p) -> None:
    p.add_argument("technique", help="programs/<name> or <name>")
    p.add_argument("--scene", default=None, help=".exr/.hdr lat-long scene (default: the built-in CC0 map)")
    p.add_argument("--precision", default=None, help="profile (default: the technique's own)")
    p.add_argument("--exposure", type=float, action="append", default=None,
                   help="exposure to show (repeatable; default: the technique's)")
    p.add_argument("--size", default="256x128", help="output size WxH (default 256x128)")
    p.add_argument("-o", "--output", default="retrogpu-out", help="output folder (default ./retrogpu-out)")


def run(args) -> int:
    module = registry.load(args.technique)
    scene = load_scene(args.scene)
    progress = Progress(1)
    progress.start(module.NAME)
    result, _ideal, rows = runner.run_one(module, scene, precision=args.precision,
                                         exposures=args.exposure, size=parse_size(args.size),
                                         progress=progress.step)
    written = runner.write_outputs(result, args.output)
    progress.done()
    print(runner.format_table(rows))
    runner.write_csv(rows, Path(args.output) / f"{module.NAME}.csv")
    if result.notes:
        print(result.notes)
    for p in written:
        print(p)
    return 0
