"""`python -m emc.map import IMAGE|YAML --out WORLD.json [--cabinet X,Y,HEADING ...|--cabinets squares]
[--start X,Y]` and `python -m emc.map show WORLD [--out PNG]`.

Exit status: 0 done, 2 bad input (a one-line message naming it; nothing written).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import NoReturn, Sequence

from emc.global_map import WorldFileError

from sim.world import parse_world

EXIT_OK, EXIT_BAD_INPUT = 0, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:   # one line, not argparse's usage block
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


class BadInput(Exception):
    """An argument that cannot be used; nothing has been written."""


def _numbers(value: str, count: int, option: str, form: str) -> tuple[float, ...]:
    parts = value.split(",")
    try:
        numbers = tuple(float(p) for p in parts)
    except ValueError:
        numbers = ()
    if len(numbers) != count or not all(math.isfinite(n) for n in numbers):
        raise BadInput(f"{option} {value!r}: expected {form} (numbers, metres and radians)")
    return numbers


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m emc.map", description="Import course heightmaps; draw worlds.")
    sub = parser.add_subparsers(dest="command", required=True)
    imp = sub.add_parser("import", help="a heightmap (PNG/PGM at 0.025 m, or a map_server YAML) to a world file")
    imp.add_argument("source", metavar="IMAGE|YAML")
    imp.add_argument("--out", required=True, metavar="WORLD.json", help="the world file to write")
    which = imp.add_mutually_exclusive_group()
    which.add_argument("--cabinet", action="append", default=[], metavar="X,Y,HEADING",
                       help="a 0.4 m cabinet centred at X,Y, its front facing HEADING (rad); repeatable")
    which.add_argument("--cabinets", choices=["squares"],
                       help="squares: every free-standing 0.3-0.5 m square block is a cabinet")
    imp.add_argument("--start", metavar="X,Y", help="centre of the start area (default: the most open spot)")
    show = sub.add_parser("show", help="draw a world (JSON, or YAML with its sidecar) to a PNG")
    show.add_argument("world", metavar="WORLD")
    show.add_argument("--out", metavar="PNG", help="the image to write (default: WORLD's name .png, here)")
    return parser


def _out_folder(path: str, option: str) -> Path:
    out = Path(path)
    if not out.resolve().parent.is_dir():
        raise BadInput(f"{option} {path}: folder {out.resolve().parent} does not exist")
    return out


def world_json(world: dict) -> str:
    """One list entry a line (points, walls, ...), as the course's map files are laid out."""
    lines = []
    for key, value in world.items():
        if isinstance(value, list) and value:
            body = ",\n".join(f"    {json.dumps(v)}" for v in value)
            lines.append(f"  {json.dumps(key)}: [\n{body}\n  ]")
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def run_import(args: argparse.Namespace) -> int:
    from emc.map.world import import_heightmap

    out = _out_folder(args.out, "--out")
    if Path(args.source).resolve() == out.resolve():
        raise BadInput(f"--out {args.out}: is the heightmap itself")
    specs = [_numbers(c, 3, "--cabinet", "X,Y,HEADING") for c in args.cabinet]
    start = _numbers(args.start, 2, "--start", "X,Y") if args.start else None
    cabinets = args.cabinets if args.cabinets else specs
    imported = import_heightmap(args.source, cabinets, start,
                                cabinet_names=[f"--cabinet {c}" for c in args.cabinet])
    parse_world(imported.world, str(out), "hospital")       # what load_world will say, before writing
    out.write_text(world_json(imported.world), encoding="utf-8")
    w = imported.world
    print(f"wrote {out}: {len(w['walls'])} wall faces, {len(w['doors'])} request doors, "
          f"{len(w['cabinets'])} cabinets" + ("; the image's border closes the map" if imported.border_closed else ""))
    for i, c in enumerate(imported.cabinets):
        kind = "the block there" if c.outline is not None else "drawn"
        print(f"  cabinet {i}: centre ({c.centre[0]:.3f}, {c.centre[1]:.3f}), front facing {c.heading:+.3f} rad ({kind})")
    a = imported.start_area
    side = float(a[:, 0].max() - a[:, 0].min())
    s = w["scenario"]["start"]
    print(f"  start area: {side:.3f} m square at ({s['x']:.3f}, {s['y']:.3f}); start heading 0")
    return EXIT_OK


def run_show(args: argparse.Namespace) -> int:
    from emc.map.show import show_world

    out = _out_folder(args.out or f"{Path(args.world).stem}.png", "--out")
    protected = [Path(args.world).resolve()]
    if Path(args.world).suffix.lower() in (".yaml", ".yml"):
        protected += [p.resolve() for p in Path(args.world).parent.glob(f"{Path(args.world).stem}.*")
                      if p.suffix.lower() in (".png", ".pgm")]
    if out.resolve() in protected:
        raise BadInput(f"--out {out}: would overwrite the world's own file; give another --out")
    world, roadmap = show_world(args.world, out)
    road = "" if roadmap is None else f", roadmap {len(roadmap.nodes)} nodes / {len(roadmap.links)} links"
    print(f"wrote {out}: {len(world.map.walls)} wall faces, {len(world.map.cabinets)} cabinets{road}")
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run_import(args) if args.command == "import" else run_show(args)
    except (BadInput, WorldFileError, ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
