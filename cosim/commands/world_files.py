"""`cosim world-mjcf` writes the MJCF of one world (open it with `python -m mujoco.viewer --mjcf FILE`);
`cosim world-figures` writes the PNG figures of docs/world.md."""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim.errors import UserError
from cosim.rundir import write_output
from world.config import ENVIRONMENTS, ROBOT_MODELS, RobotConfig, WorldConfig


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("world-mjcf", help="write the MJCF of a world", description=__doc__)
    p.add_argument("--environment", default="clutter", help=f"one of: {', '.join(ENVIRONMENTS)}")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--density", type=float, default=None, help="clutter density, paper measure, fraction")
    p.add_argument("--obstacle-count", type=int, default=None)
    p.add_argument("--gap-arena", default="large")
    p.add_argument("--gap-width", type=float, default=4.0, help="variable gap [m]")
    p.add_argument("--corridor-width", type=float, default=6.0, help="centre-line width [m]")
    p.add_argument("--box-size", default="small")
    p.add_argument("--robot", default="kinematic", help=f"one of: {', '.join(ROBOT_MODELS)}")
    p.add_argument("--out", type=Path, required=True, help="MJCF file to write")
    p.set_defaults(func=write_mjcf)
    f = sub.add_parser("world-figures", help="write the world figures (PNG) of docs/world.md")
    f.add_argument("--out", type=Path, default=Path("docs/img"), help="folder for the PNG files")
    f.set_defaults(func=write_figures)


def write_mjcf(args: argparse.Namespace) -> int:
    from world.world import World

    cfg = WorldConfig(environment=args.environment, seed=args.seed, density=args.density,
                      obstacle_count=args.obstacle_count, gap_arena=args.gap_arena, gap_width_m=args.gap_width,
                      corridor_width_m=args.corridor_width, box_size=args.box_size,
                      robot=RobotConfig(model=args.robot))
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
