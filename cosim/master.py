"""The in-process lockstep master: world, relay and brain on one LCM bus (memq by default), stepped together.

One communication step [t0, t1):
  1. the relay releases the motor commands due before t1 (MOTOR_DELAYED); the world queues them;
  2. the world advances to t1, applying each command at its exact utime, and publishes the EVENTS packets of the
     frames in (t0, t1] and a ROBOT_STATE per frame time;
  3. the relay takes the packets in and releases those due before t1 (EVENTS_DELAYED);
  4. the brain steps over [t0, t1) with the events delivered in it and publishes MOTOR (utime t1) and
     NETWORK_ACTIVITY.
After every stage the master waits until each published message has come back through the bus (the recorder
subscribes to all channels), so memq and udpm give the same order and the same result.

Timing rule (docs/cosim.md): an event stamped t_e reaches the SNN at t_e + one camera period + the relay's sensor
delay; the command computed for the step ending at t acts on the robot from t + the relay's motor delay. Before
the first command arrives the robot holds the brain's initial read-out (its state at t = 0).
"""

from __future__ import annotations

import json
import operator
import struct
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np

import gapfinder
import cosim
from cosim import channels, lcm_codec, plots
from cosim.brains import Events, open_brain
from cosim.config import RunConfig
from cosim.errors import UserError
from cosim.lcm_bus import Bus, ChannelStats, Handler, decode_counted
from cosim.metrics import trajectory_metrics
from cosim.recorder import LOG_FILE, Recorder
from cosim.relay import Relay, RelayNode
from cosim.roles import BrainNode, WorldNode
from cosim.rundir import RunFolder, to_json

EXCHANGE_TIMEOUT_S = 2.0
# populations whose spikes are published and drawn: the decision and motor stages of the network
RASTER_POPULATIONS = ("INT_LR", "INT_RL", "INT", "WTA", "MOT1", "MOT2", "GI", "OFI", "ET")
METADATA_PERIOD_US = 1_000_000
# event_packet_t on the wire: the 8-byte fingerprint, then its first field, utime (int64, big-endian)
_UTIME = struct.Struct(">q")
_UTIME_AT = 8
# event packets remembered for a re-send: 1.28 s of camera frames, more than the relay's longest delay
RESENT_PACKETS = 256
# what must be unchanged for a re-send: the header fields after utime (equal), the arrays (the same objects)
_PACKET_FIELDS = operator.attrgetter("seq", "sensor_id", "width", "height", "dropped", "x", "y", "polarity", "dt_us")


class CountingBus(Bus):
    """The master's bus. It counts what it publishes, so the master can wait until all of it has come back.

    On memq (inside this process) a packet that comes back with exactly the bytes this bus published reaches its
    subscribers as the message object that was published: the bytes went over the bus and into the log, and
    decoding them again would only rebuild that object. Any other packet on memq (one published past this bus)
    and every packet of a real transport is decoded and validated as on any Bus. A published message therefore
    belongs to its receivers: the publisher does not change it afterwards.
    """

    def __init__(self, url: str | None = None) -> None:
        super().__init__(url)
        self.published = 0
        self.memq = self.url.startswith("memq://")
        self._sent: deque[tuple[str, bytes, object]] = deque()  # published on memq, not yet back
        # the last RESENT_PACKETS event packets this bus has sent: id -> (packet, bytes, _PACKET_FIELDS)
        self._packets: dict[int, tuple] = {}
        # memq: one LCM subscription takes every packet and hands it to the subscribers of its channel (in the
        # order they subscribed), with the published message if the packet is one of this bus's own
        self._routes: dict[str, list[Callable[[str, bytes, object], None]]] = {}
        self._raw: list[Callable[[str, bytes], None]] = []  # and then to every raw subscriber
        if self.memq:
            self._subscriptions.append(self.lcm.subscribe(".*", self._on_any))

    def publish(self, channel: str, msg: object) -> None:
        data = self._encode(msg) if type(msg) is lcm_codec.EventPacket else lcm_codec.encode(msg)
        self.lcm.publish(channel, data)
        self.published += 1
        if self.memq:
            self._sent.append((channel, data, msg))

    def _encode(self, packet: lcm_codec.EventPacket) -> bytes:
        """An event packet sent again with only its utime changed (the relay's EVENTS_DELAYED) is the bytes it was
        sent with, with the new utime written in; anything else is encoded anew."""
        fields = _PACKET_FIELDS(packet)
        packets = self._packets
        sent = packets.pop(id(packet), None)  # the entry holds the packet, so its id is not reused meanwhile
        data = None
        if sent is not None and sent[2][:5] == fields[:5] and all(map(operator.is_, sent[2][5:], fields[5:])):
            try:
                data = b"".join((sent[1][:_UTIME_AT], _UTIME.pack(packet.utime), sent[1][_UTIME_AT + _UTIME.size:]))
            except struct.error:
                pass  # out of range: the codec names the field
        if data is None:
            data = lcm_codec.encode(packet)
        packets[id(packet)] = (packet, data, fields)
        if len(packets) > RESENT_PACKETS:  # the oldest (lost at the relay, or never sent again) goes
            del packets[next(iter(packets))]
        return data

    def _on_any(self, channel: str, data: bytes) -> None:
        sent = self._sent
        own = None
        if sent:
            head = sent[0]
            if head[1] == data and head[0] == channel:
                own = sent.popleft()[2]
        for deliver in self._routes.get(channel, ()):
            deliver(channel, data, own)
        for handler in self._raw:
            handler(channel, data)

    def subscribe_raw(self, handler: Callable[[str, bytes], None]) -> None:
        """As Bus.subscribe_raw; on memq through this bus's one LCM subscription (after the decoded ones)."""
        if self.memq:
            self._raw.append(handler)
        else:
            super().subscribe_raw(handler)

    def subscribe(self, channel: str, message_type: type, handler: Handler, source: str | None = None,
                  first_seq: int | None = None) -> ChannelStats:
        """As Bus.subscribe (exact channel names); on memq this bus's own messages arrive as published."""
        if not self.memq:
            return super().subscribe(channel, message_type, handler, source, first_seq)
        decode, stats, accept = self._channel(channel, message_type, handler, source, first_seq)

        def deliver(received_channel: str, data: bytes, msg: object) -> None:
            if type(msg) is not message_type:  # not published by this bus: validated as on any Bus
                msg = decode_counted(decode, stats, received_channel, data)
                if msg is None:
                    return
            accept(received_channel, msg)

        self._routes.setdefault(channel, []).append(deliver)
        return stats

    def close(self) -> None:
        self._routes.clear()
        self._raw.clear()
        super().close()

    def exchange(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Dispatch until done() (True), or False after timeout_s. On memq, until every packet this bus published
        has come back: each one is already queued there (none can be lost), so it is taken without a wait."""
        if not self.memq:
            return self.handle_until(done, timeout_s)
        handle, sent = self.lcm.handle, self._sent
        while sent:
            handle()
        return done()


@dataclass
class Timing:
    """Time of the closed loop [s]: wall clock and process CPU time, and the shares of world and brain in them
    (the files written after the loop are timed apart, as files_s in the summary). The CPU shares are the ones to
    trust on a machine that other work shares."""

    wall_s: float
    cpu_s: float
    world_s: float
    brain_s: float
    simulated_s: float
    world_cpu_s: float | None = None  # None: not measured (roles in other processes)
    brain_cpu_s: float | None = None

    @property
    def master_s(self) -> float:
        return self.wall_s - self.world_s - self.brain_s

    @property
    def rtf(self) -> float:
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("inf")

    @property
    def rtf_cpu(self) -> float:
        return self.simulated_s / self.cpu_s if self.cpu_s > 0 else float("inf")

    @property
    def master_pct(self) -> float:
        return 100.0 * self.master_s / self.wall_s if self.wall_s > 0 else 0.0

    def cpu_pct(self, part: str) -> float | None:
        """Share of the loop's CPU time spent in 'world', 'brain' or 'master' (the rest); None if not measured."""
        if self.cpu_s <= 0 or self.world_cpu_s is None or self.brain_cpu_s is None:
            return None
        spent = {"world": self.world_cpu_s, "brain": self.brain_cpu_s,
                 "master": self.cpu_s - self.world_cpu_s - self.brain_cpu_s}[part]
        return 100.0 * spent / self.cpu_s


@dataclass
class RunResult:
    summary: dict
    timing: Timing


def _bus_url(config: RunConfig) -> str:
    if config.transport == "memq":
        return "memq://"
    from cosim.lcm_bus import resolve_url

    return resolve_url(config.lcm_url)


def _metadata(run_id: str, config_json: str) -> gapfinder.run_metadata_t:
    msg = gapfinder.run_metadata_t()
    msg.wall_utime = time.time_ns() // 1000
    msg.run_id, msg.config_json = run_id, config_json
    msg.software_version, msg.node = cosim.__version__, "master"
    return msg


class Master:
    """Builds the three roles on one bus and runs them in lockstep into a run folder."""

    def __init__(self, config: RunConfig, folder: RunFolder,
                 on_brain_input: Callable[[int, int, Events], None] | None = None) -> None:
        from world import World

        self.config = config
        self.folder = folder
        self.world = World(config.world)
        camera = config.world.camera
        self.brain = open_brain(config.brain, config.step_us, camera.period_us, camera.cap)
        self.bus: CountingBus | None = None
        try:
            self.bus = CountingBus(_bus_url(config))
            self.recorder = Recorder(self.bus, folder.file(LOG_FILE), self.brain.populations, camera.width,
                                     camera.height)
        except BaseException:
            self.brain.close()
            if self.bus is not None:
                self.bus.close()
            raise
        self.relay = Relay(config.relay)
        self.relay_node = RelayNode(self.bus, self.relay)
        self.world_node = WorldNode(self.bus, self.world, on_sample=self.recorder.sample,
                                    on_applied=self.recorder.motor_applied, on_frame=self.recorder.frame)
        self.brain_node = BrainNode(self.bus, self.brain, camera.period_us, on_output=self.recorder.motor_computed,
                                    on_activity=self.recorder.activity, on_input=on_brain_input,
                                    spike_populations=RASTER_POPULATIONS)
        self.resolved = {"run_id": folder.final.name, "config": config.to_dict(),
                         "brain_parameters": self.brain.parameters, "brain_populations": list(self.brain.populations),
                         "obstacles": self.world.layout.obstacle_count,
                         "density_true": _finite(self.world.density_true)}

    def _all_back(self) -> bool:
        return self.recorder.logged >= self.bus.published

    def _exchange(self, clock_us: int) -> None:
        """Deliver every message published so far; fail if the bus loses one."""
        self.recorder.clock_us = clock_us
        bus = self.bus
        if not bus.exchange(self._all_back, EXCHANGE_TIMEOUT_S):
            raise RuntimeError(f"LCM bus {bus.url}: {bus.published - self.recorder.logged} of {bus.published} "
                               f"messages did not come back within {EXCHANGE_TIMEOUT_S:g} s")

    def run(self, progress: Callable[[int], None] | None = None) -> RunResult:
        config, world = self.config, self.world
        step = config.step_us
        config_json = json.dumps(self.resolved, sort_keys=True)
        began, began_cpu = time.perf_counter(), time.process_time()
        try:
            self.bus.publish(channels.RUN_METADATA, _metadata(self.resolved["run_id"], config_json))
            first = self.brain_node.start()
            self.world_node.command_now(first.forward_velocity, first.yaw_rate)
            self.world_node.sample()
            self._exchange(0)
            for k in range(config.steps):
                t0, t1 = k * step, (k + 1) * step
                self.relay_node.release(t1)
                self._exchange(t0)
                self.world_node.advance(t1)
                self._exchange(world.t_us)
                if world.outcome is not None:
                    break
                self.relay_node.release(t1)
                self._exchange(t1)
                self.brain_node.step(t0, t1)
                if t1 // METADATA_PERIOD_US != t0 // METADATA_PERIOD_US:
                    self.bus.publish(channels.RUN_METADATA, _metadata(self.resolved["run_id"], config_json))
                self._exchange(t1)
                if progress:
                    progress(t1)
        finally:
            self.recorder.close()
            self.brain.close()
            self.bus.close()
        wall, cpu = time.perf_counter() - began, time.process_time() - began_cpu
        timing = Timing(wall, cpu, self.world_node.busy_s, self.brain_node.busy_s, world.t_us / 1e6,
                        self.world_node.busy_cpu_s, self.brain_node.busy_cpu_s)
        summary = self._summary(timing)
        began = time.perf_counter()
        self._write_files(summary)
        summary["files_s"] = time.perf_counter() - began
        return RunResult(summary, timing)

    # -- results --------------------------------------------------------------------------------------------
    def _summary(self, timing: Timing) -> dict:
        world, rec = self.world, self.recorder
        outcome = world.outcome or "timed_out"
        event_us = world.outcome_t_us if world.outcome else world.t_us
        metrics = trajectory_metrics(*(rec.trajectory_array(c) for c in ("x", "y", "clearance_centre_m",
                                                                          "clearance_surface_m",
                                                                          "distance_from_start_m")),
                                     outcome=outcome, event_us=event_us)
        relay = self.relay.stats()
        return {
            "status": "finished",
            "run_id": self.resolved["run_id"],
            **metrics,
            "end_us": world.t_us,
            "obstacle_id": world.outcome_obstacle_id if outcome == "collided" else None,
            "brain": self.config.brain.kind,
            "events": rec.events,
            "event_packets": rec.packets,
            "events_dropped": rec.dropped,
            "packets_lost": relay["sensor"]["lost"] + relay["motor"]["lost"],
            "packets_late": relay["sensor"]["late"] + relay["motor"]["late"],
            "relay": relay,
            "motor_commands": len(rec.motor),
            "spikes": rec.spike_totals(),
            "spikes_unlisted": getattr(self.brain, "spikes_lost", 0),  # FMI 3.0: beyond its spike list (raster)
            "wall_s": timing.wall_s,
            "real_time_factor": timing.rtf,
            "master_pct": timing.master_pct,
            "cpu_s": timing.cpu_s,
            "cpu_pct": {part: timing.cpu_pct(part) for part in ("world", "brain", "master")},
        }

    def _write_files(self, summary: dict) -> None:
        folder, rec = self.folder, self.recorder
        folder.write_text("config.json", to_json(self.resolved))
        folder.write_text("trajectory.csv", rec.trajectory_csv())
        folder.write_text("motor.csv", rec.motor_csv())
        folder.write_text("spikes.csv", rec.spikes_csv())
        x, y = rec.trajectory_array("x"), rec.trajectory_array("y")
        title = (f"{self.config.world.environment}, {self.world.layout.obstacle_count} obstacles, seed "
                 f"{self.config.world.seed}: {summary['outcome']} after {summary['time_s']:.2f} s")
        plots.trajectory(folder.file("trajectory.png"), self.world.layout, x, y, rec.last_sample[3],
                         summary["outcome"], title)
        steps_t, counts = rec.spike_steps()
        plots.spike_raster(folder.file("spike_raster.png"), rec.populations, getattr(self.brain, "sizes", None),
                           rec.spike_record(), steps_t, counts, RASTER_POPULATIONS)
        plots.event_heatmap(folder.file("event_heatmap.png"), rec.event_map,
                            f"{rec.events} camera events ({rec.dropped} dropped by the per-frame cap)")


def _finite(value: float) -> float | None:
    return value if np.isfinite(value) else None


def run(config: RunConfig, folder: RunFolder, progress: Callable[[int], None] | None = None,
        on_brain_input: Callable[[int, int, Events], None] | None = None) -> RunResult:
    """One closed-loop run into `folder` (the caller finishes the folder with the summary)."""
    if config.mode != "in-process":
        raise UserError(f"mode must be in-process for this master (got {config.mode!r})")
    return Master(config, folder, on_brain_input).run(progress)
