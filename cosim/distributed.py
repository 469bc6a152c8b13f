"""The distributed co-simulation: world, relay and brain as separate processes on LCM udpm, driven by the master.

`NodeSet` starts the node processes (cosim.nodes.*, or the C program gf_brain_node as the brain) and watches
them; `DistributedMaster` drives them with the lockstep protocol (cosim.lockstep) and records the run from the
bus into the same run folder the in-process master writes: it logs every channel, takes the frames from EVENTS,
the motor table from MOTOR, the spike counts from NETWORK_ACTIVITY, the world's own record (trajectory rows with
its measurements, when each command acted) from the world's acks, and the outcome and the relay's figures from
the nodes' STOP reports. It follows the sequence numbers of the five data channels and watches the relay's links
from both ends, so lost, duplicated, reordered, foreign and delayed packets are in the summary (lcm_channels).
"""

from __future__ import annotations

import json
import math
import os
import signal
import struct
import subprocess
import sys
import tempfile
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Callable

import numpy as np

import gapfinder
from cosim import channels, lockstep, paths
from cosim.brains import Spikes
from cosim.config import RunConfig
from cosim.errors import UserError
from cosim.lcm_bus import Bus, resolve_url
from cosim.lcm_codec import EventPacket
from cosim.lockstep import Coordinator, NodeFailure
from cosim.master import METADATA_PERIOD_US, RASTER_POPULATIONS, Master, RunResult, Timing, _finite, _metadata
from cosim.nodes import runconfig
from cosim.recorder import LOG_FILE, TRAJECTORY_COLUMNS, Recorder
from cosim.relay import LinkWatch
from cosim.rundir import RunFolder

BRAIN_NODES = ("python", "c")  # the SNN host of the brain node: Python (FMU / ctypes core) or the C program
C_BRAIN_PROGRAM = "cosim/brain_c/gf_brain_node"
STOP_TIMEOUT_S = 1.0  # a node that does not leave within this after STOP (or SIGTERM) is killed
FAILED_GRACE_S = 0.3  # after a failure the others get this long to leave: the master must end within 2 s


@dataclass(frozen=True)
class NodeOptions:
    """How the distributed set is made.

    brain_node: python (cosim.nodes.brain hosting brain.kind) or c (gf_brain_node: the core and liblcm, no Python;
      needs brain.kind c).
    lcm_url: the bus of the nodes (default: $LCM_DEFAULT_URL or the loopback multicast URL).
    realtime_factor: None = lockstep (exactly the in-process result); a number = real-time mode, every node paced
      to the wall clock at that many simulated seconds per second (1 = real time).
    """

    brain_node: str = "python"
    lcm_url: str | None = None
    realtime_factor: float | None = None

    def check(self, config: RunConfig) -> None:
        if self.brain_node not in BRAIN_NODES:
            raise UserError(f"brain node must be one of {', '.join(BRAIN_NODES)} (got {self.brain_node!r})")
        if self.brain_node == "c" and config.brain.kind != "c":
            raise UserError(f"the C brain node hosts the C core: brain kind must be c (got {config.brain.kind!r})")
        if self.realtime_factor is not None and not (isinstance(self.realtime_factor, (int, float))
                                                     and 0.01 <= self.realtime_factor <= 100):
            raise UserError(f"real-time factor must be within 0.01..100 (got {self.realtime_factor!r})")
        url = resolve_url(self.lcm_url)
        if not url.startswith("udpm://"):
            raise UserError(f"distributed nodes need an LCM URL that crosses processes, udpm://... (got {url!r})")


def brain_node_for(config: RunConfig) -> str:
    """The brain node that hosts config.brain.kind: the C program for c, Python (FMPy) for the FMUs."""
    return "c" if config.brain.kind == "c" else "python"


def c_brain_argv(config: RunConfig, url: str, run_id: str | None) -> list[str]:
    """The C brain node's command line: the brain settings it needs (it reads no JSON)."""
    brain, camera = config.brain, config.world.camera
    argv = [str(paths.built(C_BRAIN_PROGRAM)), "--lcm-url", url, "--network", brain.network,
            "--profile", brain.profile, "--input-mode", brain.input_mode, "--seed", str(brain.seed),
            "--frame-us", str(camera.period_us), "--events-per-frame", str(camera.cap),
            "--step-us", str(config.step_us), "--config-digest", runconfig.digest(config),
            "--record-populations", ",".join(RASTER_POPULATIONS), "--end-us", str(config.steps * config.step_us)]
    for name, value in sorted(brain.parameters.items()):
        argv += ["--param", f"{name}={value!r}"]
    if run_id is not None:
        argv += ["--run-id", run_id]
    return argv


def node_argv(node: str, config: RunConfig, config_path: Path, options: NodeOptions, run_id: str | None
              ) -> list[str]:
    url = resolve_url(options.lcm_url)
    if node == "brain" and options.brain_node == "c":
        return c_brain_argv(config, url, run_id)
    argv = [sys.executable, "-m", f"cosim.nodes.{node}", "--config", str(config_path), "--lcm-url", url]
    return argv + (["--run-id", run_id] if run_id is not None else [])


def _ended(code: int) -> str:
    if code < 0:
        return f"was killed by {signal.Signals(-code).name}"
    return f"exited with status {code}"


class NodeSet:
    """The three node processes of one configuration, started together and stopped together.

    Their standard error goes to `<node>.log` in `log_dir`; a node that ends early is reported by `gone()`
    with the last line it wrote.
    """

    def __init__(self, config: RunConfig, options: NodeOptions, run_id: str | None, log_dir: Path) -> None:
        options.check(config)
        self.log_dir = Path(log_dir)
        self.config_path = self.log_dir / "config.json"
        self.config_path.write_text(runconfig.to_json(config))
        self.argv = {node: node_argv(node, config, self.config_path, options, run_id) for node in lockstep.NODES}
        self.processes: dict[str, subprocess.Popen] = {}
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        try:
            for node, argv in self.argv.items():
                with open(self.log_dir / f"{node}.log", "wb") as log:
                    self.processes[node] = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log,
                                                            stderr=subprocess.STDOUT, cwd=paths.REPO, env=env)
        except BaseException:
            self.stop()
            raise

    def last_line(self, node: str) -> str:
        try:
            lines = (self.log_dir / f"{node}.log").read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return lines[-1] if lines else ""

    def gone(self) -> dict[str, str]:
        """node -> what happened, for every node process that has ended."""
        out = {}
        for node, process in self.processes.items():
            code = process.poll()
            if code is not None:  # a node that exits on its own says why in its last line; a signal says it all
                said = self.last_line(node) if code > 0 else ""
                out[node] = f"(pid {process.pid}) {_ended(code)}" + (f": {said}" if said else "")
        return out

    def stop(self, grace_s: float = STOP_TIMEOUT_S) -> dict[str, int]:
        """End every node still running (SIGTERM, then SIGKILL after grace_s); their exit codes."""
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
                process.send_signal(signal.SIGCONT)  # a stopped process acts on the SIGTERM only once continued
        deadline = time.monotonic() + grace_s
        codes = {}
        for node, process in self.processes.items():
            try:
                codes[node] = process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                codes[node] = process.wait()
        return codes

    def wait(self, timeout_s: float) -> dict[str, int]:
        """Let the nodes leave on their own (after STOP), killing the ones that do not."""
        deadline = time.monotonic() + timeout_s
        for process in self.processes.values():
            try:
                process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        return self.stop()


# ---------------------------------------------------------------------------------------------------------------
# The master of a distributed run

FREE_LEAD_S = 0.3  # real-time mode: simulated time 0 is this far in the future when FREE goes out
# what every node publishes without gaps (the relay's outputs may have gaps: its loss)
LOSSLESS_CHANNELS = (channels.EVENTS, channels.MOTOR, channels.NETWORK_ACTIVITY)
LATENCY_CHANNELS = (channels.EVENTS, channels.EVENTS_DELAYED, channels.MOTOR, channels.MOTOR_DELAYED)
# the data channels whose sequence the master follows (summary lcm_channels); the relayed ones with their source
WATCHED_CHANNELS = (*LOSSLESS_CHANNELS, channels.EVENTS_DELAYED, channels.MOTOR_DELAYED)
# the first sequence number of each (the master subscribes before the run starts): the camera's first image is its
# reference, so its first packet is seq 1; the brain's read-out at START is MOTOR seq 0
FIRST_SEQ = {channels.EVENTS: 1, channels.MOTOR: 0, channels.NETWORK_ACTIVITY: 0}


class LatencyHistogram:
    """Latencies [ms] counted in bins 1 % wide from 1 us to 100 s (and one bin below): a run of any length takes
    the same memory. Count, mean, min and max are exact, a percentile is its bin's centre (within 0.5 %)."""

    LOW_MS, RATIO = 1e-3, 1.01
    BINS = 1 + math.ceil(math.log(1e5 / LOW_MS) / math.log(RATIO))

    def __init__(self) -> None:
        self.counts = np.zeros(self.BINS + 1, np.int64)  # [0]: below LOW_MS (or early), [BINS]: beyond 100 s
        self.n, self.total, self.low, self.high = 0, 0.0, math.inf, -math.inf
        self._per_bin = 1.0 / math.log(self.RATIO)

    def add(self, ms: float) -> None:
        self.n += 1
        self.total += ms
        self.low, self.high = min(self.low, ms), max(self.high, ms)
        i = 0 if ms < self.LOW_MS else min(self.BINS, 1 + int(math.log(ms / self.LOW_MS) * self._per_bin))
        self.counts[i] += 1

    def percentile(self, q: float) -> float:
        i = int(np.searchsorted(np.cumsum(self.counts), math.ceil(q / 100 * self.n)))
        centre = self.LOW_MS * self.RATIO ** (i - 0.5) if i else self.low
        return min(max(centre, self.low), self.high)

    def figures(self) -> dict[str, float]:
        if not self.n:
            return {"messages": 0}
        return {"messages": self.n, "mean": self.total / self.n, "p50": self.percentile(50),
                "p99": self.percentile(99), "max": self.high}


class Latency:
    """Real-time mode: how much later than its time stamp each message reaches this process [ms of wall time].

    A message stamped u is due at wall time w0 + u / factor; EVENTS is late by the world's frame computation plus
    transport, EVENTS_DELAYED and MOTOR_DELAYED by the relay's scheduling plus transport, MOTOR by the brain's
    step computation plus transport. Only the stamp is read: utime is the first field of event_packet_t and of
    motor_command_t, right after the 8-byte fingerprint."""

    def __init__(self) -> None:
        self.late_ms = {c: LatencyHistogram() for c in LATENCY_CHANNELS}

    def start(self, w0_s: float, w1_s: float, t_end_us: int, bus: Bus) -> None:
        wall_per_us = (w1_s - w0_s) / t_end_us

        def on_packet(channel: str, data: bytes) -> None:
            if len(data) >= 16:
                (utime,) = struct.unpack_from(">q", data, 8)
                self.late_ms[channel].add((time.time() - w0_s - utime * wall_per_us) * 1e3)

        for channel in LATENCY_CHANNELS:
            bus.lcm.subscribe(channel, on_packet)

    def figures(self) -> dict[str, dict[str, float]]:
        return {channel: histogram.figures() for channel, histogram in self.late_ms.items()}


@dataclass
class RemoteWorld:
    """What the master knows of the world node: the arena (built here from the same configuration, never
    stepped) and, after STOP, where the run ended."""

    layout: object
    density_true: float
    t_us: int = 0
    outcome: str | None = None
    outcome_t_us: int | None = None
    outcome_obstacle_id: int = -1


class RemoteRelay:
    """The relay node's link figures, as its STOP report gives them."""

    def __init__(self) -> None:
        self.figures: dict = {}

    def stats(self) -> dict:
        return self.figures


@dataclass
class RemoteBrain:
    """What the plots need of the brain node: its population sizes, where it reports them (the C core)."""

    sizes: dict | None


class DistributedMaster(Master):
    """The in-process master's recording and results (its _summary and _write_files), with the three roles in
    other processes: this constructor connects to them instead of building them."""

    def __init__(self, config: RunConfig, folder: RunFolder, options: NodeOptions,
                 watch: lockstep.Watch | None = None) -> None:
        from world import World  # the arena (layout, density) for the summary and the plots; the node steps it

        self.config, self.folder, self.options = config, folder, options
        self.run_id = folder.final.name
        arena = World(config.world)
        self.world = RemoteWorld(arena.layout, arena.density_true)
        self.relay = RemoteRelay()
        self.brain = RemoteBrain(None)
        self.bus = Bus(resolve_url(options.lcm_url))
        self.coordinator = Coordinator(self.bus, self.run_id, watch, on_ack=self._on_world_ack)
        # (motor seq, utime it acted) as the world reports them, until the master has the command's MOTOR
        self._applied: deque[tuple[int, int]] = deque()
        self._world_reached, self._world_done = 0, False
        self.recorder: Recorder | None = None
        self.latency = Latency() if options.realtime_factor is not None else None
        # a delay spike: a packet a camera frame or more behind its link's configured delay and jitter scale
        period = config.world.camera.period_us
        self.links = {channels.EVENTS_DELAYED: LinkWatch(config.relay.sensor.delay_us + config.relay.sensor.jitter_us
                                                         + period),
                      channels.MOTOR_DELAYED: LinkWatch(config.relay.motor.delay_us + config.relay.motor.jitter_us
                                                        + period)}

    # -- recording from the bus -----------------------------------------------------------------------------
    def _record(self, populations: tuple[str, ...]) -> None:
        camera = self.config.world.camera
        self.recorder = rec = Recorder(self.bus, self.folder.file(LOG_FILE), populations, camera.width,
                                       camera.height)
        sensor, motor = self.links[channels.EVENTS_DELAYED], self.links[channels.MOTOR_DELAYED]

        def on_events(_channel: str, packet: EventPacket) -> None:
            rec.frame(packet)  # the frame's fields
            sensor.sent(packet.seq, packet.utime)

        def on_motor(_channel: str, msg: gapfinder.motor_command_t) -> None:
            rec.motor_computed(msg)
            motor.sent(msg.seq, msg.utime)

        bus, first = self.bus, FIRST_SEQ
        bus.subscribe(channels.EVENTS, EventPacket, on_events, first_seq=first[channels.EVENTS])
        bus.subscribe(channels.MOTOR, gapfinder.motor_command_t, on_motor, first_seq=first[channels.MOTOR])
        bus.subscribe(channels.NETWORK_ACTIVITY, gapfinder.network_activity_t, self._on_activity,
                      first_seq=first[channels.NETWORK_ACTIVITY])
        bus.subscribe(channels.EVENTS_DELAYED, EventPacket, lambda _c, p: sensor.arrived(p.seq, p.utime),
                      source=channels.EVENTS, first_seq=first[channels.EVENTS])
        bus.subscribe(channels.MOTOR_DELAYED, gapfinder.motor_command_t, lambda _c, m: motor.arrived(m.seq, m.utime),
                      source=channels.MOTOR, first_seq=first[channels.MOTOR])

    def _on_world_ack(self, msg: gapfinder.step_ack_t) -> None:
        """The world's own record of what it did, in order: trajectory rows and when commands acted."""
        if msg.node != "world" or self.recorder is None:
            return
        report = lockstep.report_of(msg)
        self._world_reached = msg.utime
        self._world_done = self._world_done or bool(report.get("done"))
        for row in report.get("samples", ()):
            self.recorder.sample(SimpleNamespace(**dict(zip(TRAJECTORY_COLUMNS, row))))
        self._applied.extend(report.get("applied", ()))
        self._record_applied()

    def _record_applied(self) -> None:
        """Record when each command acted once the master has its MOTOR (the brain sends them in order)."""
        motor = self.bus.stats.get(channels.MOTOR)
        last = -1 if motor is None or motor.last_seq is None else motor.last_seq
        applied = self._applied
        while applied and applied[0][0] <= last:
            self.recorder.motor_applied(*applied.popleft())

    def _on_activity(self, _channel: str, msg: gapfinder.network_activity_t) -> None:
        counts = np.array(msg.spike_count, np.int64)
        spikes = (Spikes(msg.utime_start + np.array(msg.spike_dt_us, np.int64),
                         np.array(msg.spike_population, np.int32), np.array(msg.spike_neuron, np.int32))
                  if msg.num_spikes else None)
        self.recorder.activity(msg.utime_start, msg.utime_end, counts, spikes)

    # -- the run --------------------------------------------------------------------------------------------
    def _join(self) -> dict[str, dict]:
        acks = self.coordinator.wait(lockstep.JOIN, lockstep.NODES, lockstep.JOIN_TIMEOUT_S,
                                     repeat_s=lockstep.JOIN_REPEAT_S)
        infos = {node: lockstep.report_of(msg) for node, msg in acks.items()}
        mine = runconfig.digest(self.config)
        for node, info in infos.items():
            if info.get("config_digest") != mine:
                raise NodeFailure(node, f"node {node} runs another configuration (digest "
                                        f"{info.get('config_digest')!r}, the master's is {mine!r})")
        return infos

    def _resolve(self, infos: dict[str, dict]) -> None:
        brain = infos["brain"]
        self.brain = RemoteBrain(brain.get("sizes"))
        self.resolved = {"run_id": self.run_id, "config": self.config.to_dict(),
                         # the C node hosts the core as configured: its parameters are the configured overrides
                         "brain_parameters": brain.get("parameters", dict(self.config.brain.parameters)),
                         "brain_populations": list(brain["populations"]),
                         "obstacles": self.world.layout.obstacle_count,
                         "density_true": _finite(self.world.density_true)}
        self.brain_host = brain.get("host", "?")

    def _stop(self) -> dict[str, dict]:
        acks = self.coordinator.wait(lockstep.STOP, lockstep.NODES, lockstep.ACK_TIMEOUT_S)
        return {node: lockstep.report_of(msg) for node, msg in acks.items()}

    def _metadata(self) -> None:
        self.bus.publish(channels.RUN_METADATA, _metadata(self.run_id, json.dumps(self.resolved, sort_keys=True)))

    def run(self, progress: Callable[[int], None] | None = None) -> RunResult:
        try:
            infos = self._join()
            self._resolve(infos)
            self._record(tuple(infos["brain"]["populations"]))
            began, began_cpu = time.perf_counter(), time.process_time()
            self._metadata()
            self.coordinator.wait(lockstep.START, lockstep.START_PARTS, lockstep.ACK_TIMEOUT_S)
            if self.latency is None:
                self._lockstep(progress)
            else:
                self._free_run(progress)
            reports = self._stop()
            if self.latency is None:
                self._check_lossless(reports)
        except BaseException as err:
            self.coordinator.publish(lockstep.STOP)  # nodes that are still there leave the run (cosim nodes)
            seen = self._faults_seen()
            if isinstance(err, NodeFailure) and seen:  # what the bus saw may be why: the run folder says it too
                raise NodeFailure(err.node, f"{err} (the master's bus saw {seen})") from None
            raise
        finally:
            if self.recorder:
                self.recorder.close()
            self.bus.close()
        wall, cpu = time.perf_counter() - began, time.process_time() - began_cpu
        if self.latency is not None:  # real time: from simulated time 0 to the world's end, as paced
            wall = self.free_wall_s
        world = reports["world"]
        self.world.t_us, self.world.outcome = world["t_us"], world["outcome"]
        self.world.outcome_t_us, self.world.outcome_obstacle_id = world["outcome_t_us"], world["outcome_obstacle_id"]
        self.relay.figures = reports["relay"]["relay"]
        # after the run: the last commands' MOTOR may have come after the world's ack; a command whose MOTOR never
        # came (lost, which lcm_seq_gaps counts) has no row to act on
        self._record_applied()
        for seq, t_us in self._applied:
            if seq in self.recorder.motor:
                self.recorder.motor_applied(seq, t_us)
        # world_s and brain_s are spent in the node processes; cpu_s is this process (master and recorder)
        timing = Timing(wall_s=wall, cpu_s=cpu, world_s=world["busy_s"], brain_s=reports["brain"]["busy_s"],
                        simulated_s=self.world.t_us * 1e-6)
        summary = self._summary(timing)
        summary.update({"mode": "distributed" if self.latency is None else "realtime", "brain_node": self.brain_host,
                        "lcm_url": self.bus.url, "lcm_seq_gaps": self._seq_gaps(),
                        "lcm_channels": self._channel_figures(),
                        # packets a node could not decode and dropped, per node and channel
                        "malformed": {node: r["malformed"] for node, r in reports.items() if r.get("malformed")}})
        if self.latency is not None:
            summary["realtime"] = {"factor": self.options.realtime_factor, "latency_ms": self.latency.figures(),
                                   "commands_late": world["commands_late"],
                                   "events_late": reports["brain"].get("events_late")}
        began = time.perf_counter()
        self._write_files(summary)
        summary["files_s"] = time.perf_counter() - began
        return RunResult(summary, timing)

    def _lockstep(self, progress: Callable[[int], None] | None) -> None:
        step = self.config.step_us
        for k in range(self.config.steps):
            t0, t1 = k * step, (k + 1) * step
            self.recorder.clock_us = t0
            acks = self.coordinator.wait(k, lockstep.PARTS, lockstep.ACK_TIMEOUT_S, t0_us=t0, t1_us=t1)
            if "outcome" in lockstep.report_of(acks["world"]):
                return
            if t1 // METADATA_PERIOD_US != t0 // METADATA_PERIOD_US:
                self._metadata()
            if progress:
                progress(t1)

    def _free_run(self, progress: Callable[[int], None] | None) -> None:
        """Real-time mode: every node runs against the wall clock; wait for the world to reach the end."""
        factor = self.options.realtime_factor
        t_end = self.config.steps * self.config.step_us
        w0 = time.time() + FREE_LEAD_S
        w1 = w0 + t_end * 1e-6 / factor
        self.latency.start(w0, w1, t_end, self.bus)

        def tick() -> None:  # the log's clock is the simulated time of the moment; the bar shows the world's
            self.recorder.clock_us = max(0, int((time.time() - w0) * 1e6 * factor))
            if progress:
                progress(self._world_reached)

        self.coordinator.free_run(int(w0 * 1e6), int(w1 * 1e6), lambda: self._world_done, tick)
        self.free_wall_s = time.time() - w0

    def _seq_gaps(self) -> dict[str, int]:
        """Messages the master missed of the channels every node sends without gaps."""
        return {c: s.lost for c, s in self.bus.stats.items() if s.lost and c in LOSSLESS_CHANNELS}

    def _channel_figures(self) -> dict[str, dict]:
        """Per data channel what arrived how; for the relay's outputs also the delay the line added."""
        out = {}
        for channel in WATCHED_CHANNELS:
            stats = self.bus.stats.get(channel)
            if stats is not None:
                link = self.links.get(channel)
                out[channel] = {**stats.figures(), **(link.figures() if link else {})}
        return out

    def _faults_seen(self) -> str:
        """The faults the bus has seen so far as text ('EVENTS_DELAYED: 3 foreign, ...'); empty if none."""
        parts = []
        for channel, figures in self._channel_figures().items():
            found = [f"{figures[k]} {k}" for k in ("lost", "duplicates", "reordered", "foreign") if figures[k]]
            if found:
                parts.append(f"{channel}: {', '.join(found)}")
        return "; ".join(parts)

    def _check_lossless(self, reports: dict[str, dict]) -> None:
        """Lockstep promises the in-process result: a message the bus lost on a channel without relay loss (here or
        at the relay's input) breaks that promise, and so does a packet of another process on the bus (the run's
        group is shared: what a node took of it cannot be told), so the run fails instead of looking right."""
        lost = {f"master {c}": n for c, n in self._seq_gaps().items()}
        lost.update({f"relay {c}": n for c, n in reports["relay"].get("lost", {}).items() if c in LOSSLESS_CHANNELS})
        foreign = {f"master {c}": s.foreign for c, s in self.bus.stats.items() if s.foreign}
        foreign.update({f"{node} {c}": n for node, r in reports.items() for c, n in r.get("foreign", {}).items()})
        problems = [f"{what}: " + ", ".join(f"{where} {n}" for where, n in found.items())
                    for what, found in (("the LCM bus lost messages of the lockstep run", lost),
                                        ("packets of another process reached the lockstep run", foreign)) if found]
        if problems:
            raise RuntimeError("; ".join(problems))


def run(config: RunConfig, folder: RunFolder, options: NodeOptions | None = None,
        progress: Callable[[int], None] | None = None) -> RunResult:
    """One closed-loop run with the nodes as processes of their own (started here, stopped at the end)."""
    options = options or NodeOptions(brain_node=brain_node_for(config))
    options.check(config)
    with tempfile.TemporaryDirectory(prefix="cosim-nodes-") as tmp:
        nodes = NodeSet(config, options, folder.final.name, Path(tmp))
        try:
            result = DistributedMaster(config, folder, options, watch=nodes.gone).run(progress)
        except BaseException:
            nodes.stop(FAILED_GRACE_S)
            raise
        codes = nodes.wait(STOP_TIMEOUT_S)
    bad = {node: code for node, code in codes.items() if code != 0}
    if bad:
        raise NodeFailure(next(iter(bad)), "; ".join(f"node {n} {_ended(c)} after the run" for n, c in bad.items()))
    return result
