"""The world and the brain as nodes on an LCM bus (the relay's node lives in cosim.relay).

WorldNode: advances the physics and the camera, applies each MOTOR_DELAYED command at its exact utime, publishes
an EVENTS packet per camera frame and a ROBOT_STATE sample per frame time.
BrainNode: turns EVENTS_DELAYED packets into events with delivery times (event time + one camera period, the
frame's read-out, + whatever the relay added to the packet's utime), steps the brain over a communication
interval with the events delivered in it and publishes MOTOR (valid from the interval's end) and
NETWORK_ACTIVITY (spike counts of every population, the spike list of the chosen ones where the brain records
spikes).
"""

from __future__ import annotations

import time
from collections import deque
from typing import Callable

import numpy as np

import gapfinder
from cosim import channels
from cosim.brains import Brain, BrainOutput, Events, Spikes, no_events
from cosim.lcm_bus import Bus
from cosim.lcm_codec import EventPacket

StateHook = Callable[[object], None]
_wall, _cpu = time.perf_counter, time.thread_time


def packet_of(frame: tuple) -> EventPacket:
    """The LCM event packet of a world EventFrame (the same fields in the same order)."""
    return EventPacket(*frame)


def _in_order(t: np.ndarray) -> bool:
    return bool((t[:-1] <= t[1:]).all())


def motor_message(utime: int, seq: int, out: BrainOutput) -> gapfinder.motor_command_t:
    msg = gapfinder.motor_command_t()
    msg.utime, msg.seq = utime, seq
    msg.forward_velocity, msg.yaw_rate = out.forward_velocity, out.yaw_rate
    msg.turning, msg.winner, msg.ofi_rate_hz = out.turning, out.winner, out.ofi_rate_hz
    return msg


class _Busy:
    """Wall-clock and CPU time spent inside one role (CPU time stays right when other work shares the core)."""

    def __init__(self) -> None:
        self.busy_s = 0.0
        self.busy_cpu_s = 0.0
        self._began = (0.0, 0.0)

    def _start(self) -> None:
        self._began = (_wall(), _cpu())

    def _stop(self) -> None:
        wall, cpu = self._began
        self.busy_s += _wall() - wall
        self.busy_cpu_s += _cpu() - cpu


class WorldNode(_Busy):
    """The world on the bus. `busy_s` / `busy_cpu_s`: wall / CPU time spent inside the world itself."""

    def __init__(self, bus: Bus, world: object, on_sample: StateHook | None = None,
                 on_applied: Callable[[int, int], None] | None = None,
                 on_frame: Callable[[object], None] | None = None) -> None:
        super().__init__()
        self.bus = bus
        self.world = world
        self.period_us = world.cfg.camera.period_us
        self._on_sample = on_sample
        self._on_applied = on_applied
        self._on_frame = on_frame
        self._commands: deque[gapfinder.motor_command_t] = deque()
        self._state_seq = 0
        bus.subscribe(channels.MOTOR_DELAYED, gapfinder.motor_command_t, self._on_command)

    def _on_command(self, _channel: str, command: gapfinder.motor_command_t) -> None:
        self._commands.append(command)

    def command_now(self, forward_velocity: float, yaw_rate: float) -> None:
        """Set the held command directly: the plant's initial condition at t = 0."""
        self.world.apply_command(forward_velocity, yaw_rate)

    def sample(self) -> None:
        """Publish the robot's state now (ROBOT_STATE) and hand it to on_sample."""
        self._start()
        state = self.world.state()
        self._stop()
        self._publish_state(state)

    def _publish_state(self, state: object) -> None:
        msg = gapfinder.robot_state_t()
        msg.utime, msg.seq = state.t_us, self._state_seq
        msg.x, msg.y, msg.yaw = state.x, state.y, state.yaw
        msg.forward_velocity, msg.yaw_rate = state.forward_velocity, state.yaw_rate
        msg.collision, msg.obstacle_id = state.collision, state.obstacle_id
        self._state_seq += 1
        self.bus.publish(channels.ROBOT_STATE, msg)
        if self._on_sample:
            self._on_sample(state)

    def _apply_due(self) -> None:
        now = self.world.t_us
        while self._commands and self._commands[0].utime <= now:
            command = self._commands.popleft()
            if command.utime < now:
                raise RuntimeError(f"motor command seq {command.seq} due at {command.utime} us reached the "
                                   f"world late, at {now} us")
            self.world.apply_command(command.forward_velocity, command.yaw_rate)
            if self._on_applied:
                self._on_applied(command.seq, now)

    def advance(self, t_end_us: int) -> None:
        """Simulate to t_end_us (or to the outcome), applying the commands at their times."""
        world = self.world
        while True:
            self._apply_due()
            if world.outcome is not None or world.t_us >= t_end_us:
                return
            target = min(t_end_us, (world.t_us // self.period_us + 1) * self.period_us)
            if self._commands:
                target = min(target, int(self._commands[0].utime))
            self._start()
            frames = world.advance(target)
            # a state sample at every frame time and at the outcome, timed with the world's step
            state = world.state() if world.t_us % self.period_us == 0 or world.outcome is not None else None
            self._stop()
            for frame in frames:
                self.bus.publish(channels.EVENTS, packet_of(frame))
                if self._on_frame:
                    self._on_frame(frame)
            if state is not None:
                self._publish_state(state)


class BrainNode(_Busy):
    """The brain on the bus. `busy_s` / `busy_cpu_s`: wall / CPU time spent inside the brain itself."""

    def __init__(self, bus: Bus, brain: Brain, frame_period_us: int,
                 on_output: Callable[[gapfinder.motor_command_t], None] | None = None,
                 on_activity: Callable[[int, int, np.ndarray, Spikes | None], None] | None = None,
                 on_input: Callable[[int, int, Events], None] | None = None,
                 spike_populations: tuple[str, ...] = ()) -> None:
        super().__init__()
        self.bus = bus
        self.brain = brain
        brain.record_only(spike_populations)
        self._population_names = list(brain.populations)  # one list for every NETWORK_ACTIVITY (never changed)
        self.period_us = frame_period_us
        self._on_output, self._on_activity, self._on_input = on_output, on_activity, on_input
        self._pending: list[Events] = []
        self._seq = 0
        self._activity_seq = 0
        bus.subscribe(channels.EVENTS_DELAYED, EventPacket, self._on_packet)

    def _on_packet(self, _channel: str, packet: EventPacket) -> None:
        t = packet.dt_us.astype(np.int64)
        t += packet.utime + self.period_us
        events = Events(packet.x, packet.y, packet.polarity, t)  # the brains take the packet's integer types
        self._pending.append(events if _in_order(t) else events.sorted())

    def _take(self, t0: int, t1: int) -> Events:
        """The events delivered in [t0, t1), in time order (equal times in the order they arrived). The waiting
        packets stay apart: a packet wholly before t1 is handed on as it is, one wholly after it waits as it is."""
        parts = [p for p in self._pending if p.count]  # each one in time order
        if any(a.t_us[-1] > b.t_us[0] for a, b in zip(parts, parts[1:])):  # packets overlap in time
            parts = [Events.joined(parts).sorted()]
        now: list[Events] = []
        self._pending = later = []
        for part in parts:
            if part.t_us[-1] < t1:
                now.append(part)
            elif part.t_us[0] >= t1:
                later.append(part)
            else:
                before, after = part.split(t1)
                now.append(before)
                later.append(after)
        if not now:
            return no_events()
        events = now[0] if len(now) == 1 else Events.joined(now)
        if events.t_us[0] < t0:
            raise RuntimeError(f"an event delivered at {events.t_us[0]} us reached the brain after the "
                               f"interval that starts at {t0} us")
        return events

    def _publish_motor(self, utime: int, out: BrainOutput) -> None:
        msg = motor_message(utime, self._seq, out)
        self._seq += 1
        self.bus.publish(channels.MOTOR, msg)
        if self._on_output:
            self._on_output(msg)

    def start(self) -> BrainOutput:
        """The read-out before the first step (valid from t = 0), published as MOTOR seq 0."""
        out = self.brain.initial_output()
        self._publish_motor(0, out)
        return out

    def step(self, t0_us: int, t1_us: int) -> BrainOutput:
        events = self._take(t0_us, t1_us)
        if self._on_input:
            self._on_input(t0_us, t1_us, events)
        self._start()
        out = self.brain.step(t0_us, t1_us, events)
        counts = self.brain.spike_counts()
        spikes = self.brain.recorded_spikes()
        self._stop()
        self._publish_motor(t1_us, out)
        self._publish_activity(t0_us, t1_us, counts, spikes)
        if self._on_activity:
            self._on_activity(t0_us, t1_us, counts, spikes)
        return out

    def _publish_activity(self, t0: int, t1: int, counts: np.ndarray, spikes: Spikes | None) -> None:
        msg = gapfinder.network_activity_t()
        msg.utime_start, msg.utime_end, msg.seq = t0, t1, self._activity_seq
        self._activity_seq += 1
        msg.num_populations = len(self._population_names)
        msg.population = self._population_names
        msg.spike_count = counts  # numpy arrays: lcm_codec writes them without a list per field
        if spikes is None:
            msg.num_spikes, msg.spike_population, msg.spike_neuron, msg.spike_dt_us = 0, [], [], []
        else:
            # population numbers index brain.populations, spike times lie within the step: in the wire's types
            # (int16, int32) the codec writes them without a range check
            msg.num_spikes = len(spikes.t_us)
            msg.spike_population, msg.spike_neuron = spikes.population.astype(np.int16), spikes.neuron
            msg.spike_dt_us = (spikes.t_us - t0).astype(np.int32)
        self.bus.publish(channels.NETWORK_ACTIVITY, msg)
