"""`cosim world-mjcf` writes the MJCF of one world (open it with `python -m mujoco.viewer --mjcf FILE`);
`cosim world-figures` writes the PNG figures of docs/world.md."""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim.errors import UserError
from cosim.rundir import write_output
from world.config import ENVIRONMENTS, ROBOT_MODELS, RobotConfig, WorldConfig


# option: (WorldConfig field, the one environment that uses it)
ENVIRONMENT_OPTIONS = {"density": ("density", "clutter"), "obstacle-count": ("obstacle_count", "clutter"),
                       "gap-arena": ("gap_arena", "gaps"), "gap-width": ("gap_width_m", "gaps"),
                       "corridor-width": ("corridor_width_m", "corridor"), "box-size": ("box_size", "box")}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("world-mjcf", help="write the MJCF of a world", description=__doc__)
    p.add_argument("--environment", default="clutter", help=f"one of: {', '.join(ENVIRONMENTS)}")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--density", type=float, default=None, help="clutter density, paper measure, fraction")
    p.add_argument("--obstacle-count", type=int, default=None, help="clutter: number of obstacles")
    p.add_argument("--gap-arena", default=None, help="gaps: large or small (default: large)")
    p.add_argument("--gap-width", type=float, default=None, help="gaps: variable gap [m] (default: 4)")
    p.add_argument("--corridor-width", type=float, default=None, help="corridor: centre-line width [m] (default: 6)")
    p.add_argument("--box-size", default=None, help="box: small or big (default: small)")
    p.add_argument("--robot", default="kinematic", help=f"one of: {', '.join(ROBOT_MODELS)}")
    p.add_argument("--out", type=Path, required=True, help="MJCF file to write")
    p.set_defaults(func=write_mjcf)
    f = sub.add_parser("world-figures", help="write the world figures (PNG) of docs/world.md")
    f.add_argument("--out", type=Path, default=Path("docs/img"), help="folder for the PNG files")
    f.set_defaults(func=write_figures)


def write_mjcf(args: argparse.Namespace) -> int:
    from world.world import World

    given = {}
    for option, (field_name, environment) in ENVIRONMENT_OPTIONS.items():
        value = getattr(args, option.replace("-", "_"))
        if value is None:
            continue
        if args.environment in ENVIRONMENTS and args.environment != environment:  # the world would ignore it
            raise UserError(f"--{option} must go with --environment {environment} (got --{option} {value} with "
                            f"--environment {args.environment})")
        given[field_name] = value
    cfg = WorldConfig(environment=args.environment, seed=args.seed, robot=RobotConfig(model=args.robot), **given)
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
