"""``retrogpu disasm FILE``: D3D8/D3D9 pixel-shader bytecode -> canonical assembly."""

from __future__ import annotations

import sys
from pathlib import Path

from ._io import read_input, write_atomic


def add_arguments(parser) -> None:
    parser.add_argument("file", help="token stream (.pso/.bin: little-endian DWORDs) or a listing")
    parser.add_argument("-o", "--output", help="write the listing here (default: stdout)")
    parser.add_argument("--no-validate", action="store_true",
                        help="print what the tokens say even if the runtime would refuse it")


def run(args) -> int:
    from ..frontend import shader

    data, name = read_input(args.file)
    if isinstance(data, bytes) and data.lstrip()[:2].lower() == b"ps":
        data = data.decode("ascii", "replace")
    program = shader(data, filename=name, validate=not args.no_validate)
    text = program.to_text()
    if args.output:
        write_atomic(Path(args.output), text.encode())
    else:
        sys.stdout.write(text)
    return 0
