"""The options that define a world, the same in every command that builds one (`cosim run`, `cosim nodes`,
`cosim world-mjcf`), and the WorldConfig they give: the MJCF written for some options is the world a run with
the same options drives in."""

from __future__ import annotations

import argparse

from cosim.errors import UserError

DEFAULT_DENSITY = 0.10  # clutter, paper measure, when neither --density nor --obstacles is given

# option: (WorldConfig field, the one environment that uses it)
ENVIRONMENT_OPTIONS = {"density": ("density", "clutter"), "obstacles": ("obstacle_count", "clutter"),
                       "gap-arena": ("gap_arena", "gaps"), "gap-width": ("gap_width_m", "gaps"),
                       "corridor-width": ("corridor_width_m", "corridor"), "box-size": ("box_size", "box")}


def _density(text: str) -> float:
    """A fraction (0.10) or a percentage (10%)."""
    try:
        return float(text[:-1]) / 100 if text.endswith("%") else float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid density {text!r}: give a fraction like 0.10 or a percentage "
                                         f"like 10%") from None


def add_world_options(p: argparse.ArgumentParser, seed_help: str) -> None:
    from world.config import (BOX_SIZES, CORRIDOR_WIDTH_M, DENSITY_MAX, ENVIRONMENTS, GAP_ARENAS, GAP_WIDTH_M,
                              PLANT_GAINS, ROBOT_MODELS, WorldConfig)

    w = p.add_argument_group("world")
    w.add_argument("--world", default="clutter", choices=ENVIRONMENTS, metavar="ENV",
                   help=f"environment, one of {', '.join(ENVIRONMENTS)} (default: clutter)")
    w.add_argument("--density", type=_density, default=None, metavar="FRACTION",
                   help="clutter obstacle density as a fraction (0.10) or percentage (10%%) in the paper's pixel "
                        f"measure, 0..{DENSITY_MAX['paper']} (default: {DEFAULT_DENSITY:.2f})")
    w.add_argument("--obstacles", type=int, default=None, metavar="N",
                   help="clutter: exact number of 1x1 m obstacles instead of a density")
    w.add_argument("--gap-arena", default=None, choices=GAP_ARENAS,
                   help=f"gaps: size of the arena with the variable gap (default: {WorldConfig.gap_arena})")
    w.add_argument("--gap-width", type=float, default=None, metavar="M",
                   help=f"gaps: width of the variable gap [m], {'..'.join(map(str, GAP_WIDTH_M))} "
                        f"(default: {WorldConfig.gap_width_m:g})")
    w.add_argument("--corridor-width", type=float, default=None, metavar="M",
                   help=f"corridor: centre-line width [m], {'..'.join(map(str, CORRIDOR_WIDTH_M))} "
                        f"(default: {WorldConfig.corridor_width_m:g})")
    w.add_argument("--box-size", default=None, choices=BOX_SIZES,
                   help=f"box: which of the empty boxes (default: {WorldConfig.box_size})")
    w.add_argument("--seed", type=int, default=0, metavar="N", help=f"{seed_help} (default: 0)")
    w.add_argument("--robot", default="kinematic", choices=ROBOT_MODELS,
                   help="robot base: kinematic (planar, exact) or physical (two driven wheels and casters) "
                        "(default: kinematic)")
    w.add_argument("--plant", default="nominal", choices=tuple(PLANT_GAINS),
                   help="plant gains: nominal (realised = commanded) or nrp (the NRP robot's 0.354 / 0.843) "
                        "(default: nominal)")


def world_config(args: argparse.Namespace) -> object:
    """The validated WorldConfig of the options (UserError on a bad value or an option the world would ignore)."""
    from world.config import RobotConfig, WorldConfig

    if args.obstacles is not None and args.density is not None:
        raise UserError("give --density or --obstacles, not both")
    given = {}
    for option, (field_name, environment) in ENVIRONMENT_OPTIONS.items():
        value = getattr(args, option.replace("-", "_"))
        if value is None:
            continue
        if args.world != environment:
            raise UserError(f"--{option} must go with --world {environment} (got --{option} {value} with "
                            f"--world {args.world})")
        given[field_name] = value
    if args.world == "clutter" and not given:
        given["density"] = DEFAULT_DENSITY
    return WorldConfig(environment=args.world, seed=args.seed, robot=RobotConfig(model=args.robot, gains=args.plant),
                       **given)
