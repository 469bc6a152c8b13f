"""What every node process shares: its command line, finding its run on the bus, serving it, failing loudly.

A node is started with the run configuration (`--config FILE`, JSON of RunConfig as cosim.distributed writes it)
and an LCM URL. With `--run-id` it serves that run and exits; without, it serves every run that a master announces
(a JOIN request with a new run id), one after another, until it is stopped (this is what `cosim nodes` starts).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from dataclasses import dataclass
from typing import Callable

import gapfinder
from cosim import channels, lcm_bus
from cosim.config import RunConfig, positive_seconds
from cosim.errors import UserError
from cosim.lcm_bus import Bus
from cosim.lockstep import JOIN, Part, Participant, Tick
from cosim.nodes import runconfig


@dataclass
class Role:
    """A node's role in one run: its lockstep parts, what it reports on JOIN and STOP, how it lets go."""

    parts: list[Part]
    info: dict
    report: Callable[[], dict]
    close: Callable[[], None] = lambda: None
    tick: Tick | None = None  # the real-time mode (cosim.lockstep.Tick)
    beat_report: Callable[[], dict | None] | None = None  # real-time mode: what each heartbeat carries


Build = Callable[[Bus, RunConfig], Role]


def parser(node: str, description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=f"python -m cosim.nodes.{node}", description=description)
    p.add_argument("--config", required=True, metavar="FILE",
                   help="run configuration as JSON (RunConfig.to_dict(); cosim nodes and cosim run write it)")
    p.add_argument("--run-id", default=None, metavar="ID",
                   help="serve only this run, then exit (default: serve every run a master announces)")
    lcm_bus.add_url_argument(p)
    p.add_argument("--idle-timeout", type=float, default=10.0, metavar="SECONDS",
                   help="leave a run whose master has been silent this long (default: 10)")
    return p


def _announced_run(bus: Bus, served: set[str]) -> str:
    """Wait for a JOIN request of a run not served yet; its id."""
    found: list[str] = []

    def on_request(_channel: str, msg: gapfinder.step_request_t) -> None:
        if msg.step == JOIN and msg.run_id not in served and not found:
            found.append(msg.run_id)

    bus.subscribe(channels.STEP_REQUEST, gapfinder.step_request_t, on_request)
    while not found:
        bus.handle(1.0)
    return found[0]


def serve_run(node: str, build: Build, config: RunConfig, url: str | None, run_id: str,
              idle_timeout_s: float) -> None:
    with Bus(url) as bus:
        role = build(bus, config)
        try:
            info = {**role.info, "config_digest": runconfig.digest(config), "software": "cosim.nodes"}

            def report() -> dict:  # the role's figures, the packets the bus dropped and the gaps it saw
                return {**role.report(), "malformed": {c: s.malformed for c, s in bus.stats.items() if s.malformed},
                        "lost": {c: s.lost for c, s in bus.stats.items() if s.lost},
                        "foreign": {c: s.foreign for c, s in bus.stats.items() if s.foreign}}

            participant = Participant(bus, run_id, node, role.parts, info, report, idle_timeout_s,
                                      tick=role.tick, t_end_us=config.steps * config.step_us,
                                      beat_report=role.beat_report)
            try:
                participant.serve()
            except Exception as err:
                participant.fail(f"{type(err).__name__}: {err}")
                raise
        finally:
            role.close()


def main(node: str, description: str, build: Build, argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.WARNING, format=f"{node} node: %(message)s")
    args = parser(node, description).parse_args(argv)
    try:
        positive_seconds("--idle-timeout", args.idle_timeout)  # nan waited for ever, -1 left at once
        lcm_bus.check_shared(lcm_bus.resolve_url(args.lcm_url))
        config = runconfig.load(args.config)
        if args.run_id is not None:
            serve_run(node, build, config, args.lcm_url, args.run_id, args.idle_timeout)
            return 0
        served: set[str] = set()
        while True:
            with Bus(args.lcm_url) as bus:
                run_id = _announced_run(bus, served)
            served.add(run_id)
            print(f"{node} node: serving run {run_id}", file=sys.stderr, flush=True)
            began = time.monotonic()
            try:
                serve_run(node, build, config, args.lcm_url, run_id, args.idle_timeout)
            except RuntimeError as err:
                print(f"{node} node: run {run_id} ended: {err}", file=sys.stderr, flush=True)
            else:
                print(f"{node} node: run {run_id} done in {time.monotonic() - began:.1f} s", file=sys.stderr,
                      flush=True)
    except UserError as err:
        print(f"{node} node: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as err:  # the master has been told (a failed STEP_ACK); one line here, no traceback
        print(f"{node} node: failed: {type(err).__name__}: {err}", file=sys.stderr)
        return 1
