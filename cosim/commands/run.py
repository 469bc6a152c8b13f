"""`cosim run`: one closed-loop run of the SNN in the MuJoCo world, recorded into a run folder.

Defaults: cluttered arena at 10 % obstacle density (the paper's pixel measure), seed 0, 60 s of simulated time,
no added delay, the FMI 3.0 FMU as the brain, 5 ms communication step, in-process lockstep over LCM memq.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from cosim.commands.world_options import add_world_options, world_config
from cosim.errors import UserError

JITTER_LAWS = ("uniform", "exponential", "halfnormal")
PATHS = ("sensor", "motor", "both")
BRAINS = {"3": "fmi3", "2": "fmi2", "c": "c"}


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep or not name:
            raise ValueError
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid --param {text!r}: expected NAME=NUMBER, e.g. tau_fac=20") from None


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The options that define a run (shared by every command that starts one)."""
    add_world_options(p, seed_help="seed of the world, the network's random sources and the relay")

    t = p.add_argument_group("clock")
    t.add_argument("--duration", type=float, default=60.0, metavar="SECONDS",
                   help="simulated time [s]; the run ends earlier on a collision or when the robot leaves the "
                        "arena (default: 60)")
    t.add_argument("--step", type=float, default=5.0, metavar="MS",
                   help="communication step [ms], a multiple of 0.1 ms (default: 5, one camera frame)")

    r = p.add_argument_group("relay (the perception-to-action delay line)")
    r.add_argument("--delay-sensor", type=float, default=0.0, metavar="MS",
                   help="fixed delay on the camera-to-SNN path [ms], 0..1000, 1 us resolution (default: 0)")
    r.add_argument("--delay-motor", type=float, default=0.0, metavar="MS",
                   help="fixed delay on the SNN-to-motor path [ms], 0..1000, 1 us resolution (default: 0)")
    r.add_argument("--jitter", type=float, default=0.0, metavar="MS",
                   help="scale of the random extra delay per message [ms] (default: 0 = none)")
    r.add_argument("--jitter-dist", default="uniform", choices=JITTER_LAWS,
                   help="law of the jitter: uniform on [0, J], exponential with mean J, halfnormal |N(0, J^2)| "
                        "(default: uniform)")
    r.add_argument("--jitter-path", default="both", choices=PATHS, help="path(s) with jitter (default: both)")
    r.add_argument("--loss", type=float, default=0.0, metavar="P",
                   help="probability that a message is lost, 0..1 (default: 0)")
    r.add_argument("--loss-path", default="both", choices=PATHS, help="path(s) with loss (default: both)")
    r.add_argument("--bandwidth", type=float, default=None, metavar="EVENTS_PER_S",
                   help="capacity of the sensor path [events/s]; packets queue behind each other (default: none)")

    b = p.add_argument_group("brain")
    b.add_argument("--fmi", default="3", choices=tuple(BRAINS),
                   help="SNN host: 3 = FMI 3.0 FMU, 2 = FMI 2.0 FMU (both through FMPy), c = the C core through "
                        "ctypes (default: 3)")
    b.add_argument("--network", default="nest", choices=("nest", "spinnaker"),
                   help="network: nest (the paper's NRP network) or spinnaker (the real-robot network) "
                        "(default: nest)")
    b.add_argument("--profile", default="paper", choices=("paper", "authors"),
                   help="weights: paper (the paper's tables) or authors (the published code) (default: paper)")
    b.add_argument("--input-mode", default="events", choices=("events", "dc"),
                   help="events: each event is a spike into its macropixel; dc: the NRP's DC injection "
                        "(default: events)")
    b.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter of the SNN core by name (repeatable), e.g. --param tau_fac=20")

    m = p.add_argument_group("master")
    m.add_argument("--mode", default="in-process", choices=("in-process", "distributed", "realtime"),
                   help="in-process: lockstep in this process (default); distributed: lockstep with world, relay "
                        "and brain as separate processes on LCM udpm (same result); realtime: those processes "
                        "paced to the wall clock (--realtime-factor), measuring the added latency")
    m.add_argument("--transport", default="memq", choices=("memq", "udpm"),
                   help="LCM provider: memq (in-process queue) or udpm (multicast; needs a multicast route) "
                        "(default: memq)")
    m.add_argument("--lcm-url", default=None, metavar="URL",
                   help="LCM URL for --transport udpm (default: $LCM_DEFAULT_URL or loopback multicast)")


def _link(args: argparse.Namespace, path: str) -> object:
    from cosim.config import LinkConfig

    on = lambda which: which in (path, "both")  # noqa: E731
    return LinkConfig(delay_ms=getattr(args, f"delay_{path}"),
                      jitter_ms=args.jitter if on(args.jitter_path) else 0.0,
                      jitter_distribution=args.jitter_dist,
                      loss=args.loss if on(args.loss_path) else 0.0,
                      bandwidth_eps=args.bandwidth if path == "sensor" else None)


def config_from_args(args: argparse.Namespace) -> object:
    """The validated RunConfig of the options (UserError on a bad value)."""
    from cosim.config import BrainConfig, RelayConfig, RunConfig

    world = world_config(args)
    relay = RelayConfig(sensor=_link(args, "sensor"), motor=_link(args, "motor"), seed=args.seed)
    brain = BrainConfig(kind=BRAINS[args.fmi], network=args.network, profile=args.profile,
                        input_mode=args.input_mode, seed=args.seed, parameters=dict(args.param))
    return RunConfig(world=world, relay=relay, brain=brain, duration_s=args.duration, step_ms=args.step,
                     transport=args.transport, lcm_url=args.lcm_url, mode=args.mode)


class Progress:
    """A one-line progress bar on stderr (a line per 10 % when stderr is not a terminal)."""

    WIDTH = 30

    def __init__(self, total_us: int, enabled: bool = True) -> None:
        self.total_us = total_us
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.began = time.perf_counter()
        self._shown = -1

    def __call__(self, t_us: int) -> None:
        if not self.enabled:
            return
        fraction = min(1.0, t_us / self.total_us)
        tick = int(fraction * (200 if self.tty else 10))
        if tick == self._shown:
            return
        self._shown = tick
        wall = time.perf_counter() - self.began
        bar = "#" * int(fraction * self.WIDTH)
        line = (f"[{bar:<{self.WIDTH}}] {t_us * 1e-6:7.2f} / {self.total_us * 1e-6:.2f} s simulated, "
                f"{t_us * 1e-6 / wall if wall > 0 else 0:5.1f}x real time")
        sys.stderr.write(("\r" + line) if self.tty else (line + "\n"))
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run the closed loop once and record it", description=__doc__)
    add_run_options(p)
    from cosim.commands.nodes import add_distributed_options  # the node set of --mode distributed / realtime

    add_distributed_options(p)
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="run folder to create (must not exist; default: runs/<UTC time>-<world>-s<seed>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # options of a node set that the mode would ignore
    for option, given, modes in (("--attach", args.attach, ("distributed", "realtime")),
                                 ("--brain-node", args.brain_node != "auto", ("distributed", "realtime")),
                                 ("--realtime-factor", args.realtime_factor is not None, ("realtime",))):
        if given and args.mode not in modes:
            raise UserError(f"{option} must go with --mode {' or '.join(modes)} (got --mode {args.mode})")
    if args.mode != "in-process":  # world, relay and brain as separate processes
        from cosim.commands.nodes import run_distributed

        return run_distributed(args)
    from cosim import master
    from cosim.rundir import RunFolder, default_path

    config = config_from_args(args)
    out = args.out or default_path(f"{config.world.environment}-s{config.world.seed}")
    progress = Progress(config.steps * config.step_us, enabled=not args.quiet)
    folder = RunFolder(out)
    try:
        with folder:
            result = master.run(config, folder, progress)
            progress.done()
            path = folder.finish(result.summary)
    except (RuntimeError, UserError) as err:  # one line; a run that had started leaves a folder marked FAILED
        progress.done()
        if not folder.final.exists():
            raise
        raise UserError(f"{err} (run folder marked failed: {folder.final})") from None
    s = result.summary
    print(f"{s['outcome']} after {s['time_s']:.3f} s simulated; {s['wall_s']:.1f} s wall "
          f"({s['real_time_factor']:.1f}x real time)", file=sys.stderr)
    print(path)
    return 0
