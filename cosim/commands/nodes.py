"""`cosim nodes`: start the distributed set -- world, relay and brain node processes on LCM -- and keep them
serving runs until Ctrl-C. A master drives them: `cosim run --mode distributed --attach` with the same run
options (the nodes check that the master's configuration is theirs). `cosim run --mode distributed` (or
`--mode realtime`) without --attach starts its own set for one run. See docs/distributed.md.

udpm needs a multicast route: on a host with a default route, ttl=0 keeps the traffic on the host; elsewhere run
inside a loopback-only network namespace: `python -m cosim.netns cosim nodes ...`.
"""

from __future__ import annotations

import argparse
import shlex
import signal
import sys
import tempfile
import time
from pathlib import Path

from cosim.config import positive_seconds
from cosim.errors import UserError

BRAIN_NODES = {"auto": None, "python": "python", "c": "c"}
REALTIME_FACTOR = 1.0  # --realtime-factor unless given


def add_distributed_options(p: argparse.ArgumentParser) -> None:
    """The options of the node set (shared by `cosim nodes` and `cosim run --mode distributed|realtime`)."""
    d = p.add_argument_group("distributed set (--mode distributed / realtime, cosim nodes)")
    d.add_argument("--brain-node", default="auto", choices=tuple(BRAIN_NODES),
                   help="brain node program: python (cosim.nodes.brain: the FMU through FMPy, or the core through "
                        "ctypes), c (gf_brain_node: the core and liblcm, no Python; needs --fmi c), auto = c for "
                        "--fmi c, python otherwise (default: auto)")
    d.add_argument("--realtime-factor", type=float, default=None, metavar="FACTOR",
                   help="--mode realtime: simulated seconds per wall-clock second, 0.01..100 (default: 1)")
    d.add_argument("--attach", action="store_true",
                   help="drive the nodes already running on the bus (started by `cosim nodes` with the same run "
                        "options) instead of starting a set for this run")


def _config(args: argparse.Namespace) -> object:
    """The run configuration of the options; the nodes' bus is recorded as its transport."""
    from cosim.commands.run import config_from_args

    mode = "realtime" if args.mode == "realtime" else "distributed"  # a node set never runs in-process
    return config_from_args(argparse.Namespace(**{**vars(args), "mode": mode, "transport": "udpm"}))


def _options(args: argparse.Namespace, config: object, realtime: bool) -> object:
    from cosim.distributed import NodeOptions, brain_node_for

    brain_node = BRAIN_NODES[args.brain_node] or brain_node_for(config)
    factor = REALTIME_FACTOR if args.realtime_factor is None else args.realtime_factor
    options = NodeOptions(brain_node=brain_node, lcm_url=args.lcm_url, realtime_factor=factor if realtime else None)
    options.check(config)
    return options


def run_distributed(args: argparse.Namespace) -> int:
    """`cosim run --mode distributed|realtime`: one run with the roles as separate processes."""
    from cosim import distributed
    from cosim.commands.run import Progress
    from cosim.rundir import RunFolder, default_path

    config = _config(args)
    options = _options(args, config, realtime=args.mode == "realtime")
    out = args.out or default_path(f"{config.world.environment}-s{config.world.seed}")
    progress = Progress(config.steps * config.step_us, enabled=not args.quiet)
    folder = RunFolder(out)
    try:
        with folder:
            if args.attach:
                result = distributed.DistributedMaster(config, folder, options).run(progress)
            else:
                result = distributed.run(config, folder, options, progress)
            progress.done()
            path = folder.finish(result.summary)
    except RuntimeError as err:  # a node failed, died or went silent: one line; the folder says FAILED
        progress.done()
        raise UserError(f"{err} (run folder marked failed: {folder.final})") from None
    s = result.summary
    print(f"{s['outcome']} after {s['time_s']:.3f} s simulated; {s['wall_s']:.1f} s wall "
          f"({s['real_time_factor']:.1f}x real time), {args.mode} with brain node {s['brain_node']}",
          file=sys.stderr)
    if "realtime" in s:
        rt = s["realtime"]
        hops = ", ".join(f"{channel} {f['p50']:.2f}/{f['p99']:.2f}" for channel, f in rt["latency_ms"].items()
                          if f["messages"])
        late = rt["commands_late"]
        print(f"added latency, median/p99 ms: {hops}; {late['late']} of {late['of']} motor commands acted late "
              f"(max {late['max_us'] / 1000:g} ms)", file=sys.stderr)
    print(path)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    from cosim.commands.run import add_run_options

    p = sub.add_parser("nodes", help="start the distributed set (world, relay, brain nodes) on LCM",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_options(p)
    add_distributed_options(p)
    p.add_argument("--for", dest="for_s", type=float, default=None, metavar="SECONDS",
                   help="stop the set after this many seconds (default: run until Ctrl-C or SIGTERM)")
    p.set_defaults(func=nodes)


def nodes(args: argparse.Namespace) -> int:
    from cosim.distributed import NodeSet
    from cosim.lcm_bus import resolve_url

    if args.for_s is not None:
        positive_seconds("--for", args.for_s)
    for option, given in (("--attach", args.attach), ("--realtime-factor", args.realtime_factor is not None)):
        if given:  # options of the master: the node set would ignore them
            raise UserError(f"{option} must go with cosim run, not cosim nodes (got {option} for the node set)")
    config = _config(args)
    options = _options(args, config, realtime=False)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))  # leave through the finally below: the nodes stop too
    with tempfile.TemporaryDirectory(prefix="cosim-nodes-") as tmp:
        nodeset = NodeSet(config, options, None, Path(tmp))
        try:
            print(f"distributed set on {resolve_url(options.lcm_url)} (logs in {tmp}):")
            for node, process in nodeset.processes.items():
                print(f"  {node:<6} pid {process.pid:<8} {shlex.join(nodeset.argv[node])}")
            print("drive it with: cosim run --mode distributed --attach <the same run options>", flush=True)
            deadline = None if args.for_s is None else time.monotonic() + args.for_s
            while deadline is None or time.monotonic() < deadline:
                gone = nodeset.gone()
                if gone:
                    node, what = next(iter(gone.items()))
                    raise UserError(f"node {node} {what}")
                time.sleep(0.2)
        finally:
            codes = nodeset.stop()
            print("stopped: " + ", ".join(f"{n} ({c})" for n, c in codes.items()), flush=True)
    return 0
