"""`cosim world-mjcf` writes the MJCF of one world (open it with `python -m mujoco.viewer --mjcf FILE`);
`cosim world-figures` writes the PNG figures of docs/world.md."""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim.commands.world_options import add_world_options, world_config
from cosim.errors import UserError
from cosim.rundir import write_output


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("world-mjcf", help="write the MJCF of a world", description=__doc__)
    add_world_options(p, seed_help="seed of the world")
    p.add_argument("--out", type=Path, required=True, help="MJCF file to write")
    p.set_defaults(func=write_mjcf)
    f = sub.add_parser("world-figures", help="write the world figures (PNG) of docs/world.md")
    f.add_argument("--out", type=Path, default=Path("docs/img"), help="folder for the PNG files")
    f.set_defaults(func=write_figures)


def write_mjcf(args: argparse.Namespace) -> int:
    from world.world import World

    cfg = world_config(args)
    text = World(cfg).mjcf
    out = args.out.resolve()
    _make_folder(out.parent, args.out)
    write_output(out, text)
    print(out)
    return 0


def _make_folder(folder: Path, option_value: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(f"--out {str(option_value)!r}: cannot make the folder {folder} ({err.strerror})") from None


def write_figures(args: argparse.Namespace) -> int:
    from world.figures import write_all

    _make_folder(args.out, args.out)
    for path in write_all(args.out):
        print(path)
    return 0
