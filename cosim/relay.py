"""The perception-to-action delay line: the robot's Odroid between camera, SNN and motors.

Each direction is a `Link`, a first-in first-out line keyed on message time stamps (integer microseconds of
simulated time), so a delay is exact whatever the communication step:

    nominal  = utime + delay + jitter            (jitter drawn per message from the named distribution)
    start    = max(nominal, link free)           (messages keep their order; a busy link makes them wait)
    release  = start + events / bandwidth        (transmission time; 0 without a bandwidth cap)

A message is lost with the configured probability before it enters the line. A message that had to wait for an
earlier one (start > nominal) is counted as late. Loss and jitter draw from their own seeded streams per link, once
per message, so switching one on never changes what the other does to any message.

`RelayNode` puts the two links on an LCM bus: EVENTS -> EVENTS_DELAYED and MOTOR -> MOTOR_DELAYED, with the
release time written into the message's utime. `LinkWatch` is a receiver's view of a link from both ends: the
delay the line added to each packet, as the master reports it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass
from fractions import Fraction
from typing import Any, Callable

import numpy as np

import gapfinder
from cosim import channels
from cosim.config import LinkConfig, RelayConfig
from cosim.lcm_bus import Bus
from cosim.lcm_codec import EventPacket

_SENSOR_STREAM, _MOTOR_STREAM = 0, 1
_LOSS_STREAM, _JITTER_STREAM = 0, 1
WATCH_WINDOW = 1000  # LinkWatch: a packet this many sequence numbers behind the newest arrival is not expected


@dataclass
class LinkStats:
    """What one link did. added_us_* are release - utime over the forwarded messages."""

    received: int = 0
    forwarded: int = 0
    lost: int = 0
    late: int = 0
    max_wait_us: int = 0
    added_us_total: int = 0
    added_us_max: int = 0

    def as_dict(self) -> dict[str, int | float]:
        out: dict[str, int | float] = asdict(self)
        out["added_us_mean"] = self.added_us_total / self.forwarded if self.forwarded else 0.0
        return out


def _jitter_sampler(distribution: str, scale_us: int, rng: np.random.Generator) -> Callable[[], int]:
    draw: Callable[[], float] = {
        "uniform": lambda: rng.uniform(0.0, scale_us),
        "exponential": lambda: rng.exponential(scale_us),
        "halfnormal": lambda: abs(rng.normal(0.0, scale_us)),
    }[distribution]
    return lambda: int(np.rint(draw()))


class Link:
    """One direction of the relay; `admit` messages as they arrive, take them back with `due`."""

    def __init__(self, config: LinkConfig, seed: int, stream: int) -> None:
        self.config = config
        self.stats = LinkStats()
        self._delay_us = config.delay_us
        loss_seq, jitter_seq = (np.random.SeedSequence(seed, spawn_key=(stream, purpose))
                                for purpose in (_LOSS_STREAM, _JITTER_STREAM))
        self._loss_rng = np.random.Generator(np.random.PCG64(loss_seq))
        self._jitter = (_jitter_sampler(config.jitter_distribution, config.jitter_us,
                                        np.random.Generator(np.random.PCG64(jitter_seq)))
                        if config.jitter_us > 0 else None)
        # exact rational arithmetic: 300 events at 60 000 events/s occupy the link 5000 us, not 5001
        self._us_per_event = Fraction(1_000_000) / Fraction(config.bandwidth_eps) if config.bandwidth_eps else None
        self._link_free_us = -(2**62)
        self._line: deque[tuple[int, int, Any]] = deque()  # (release, utime, message)

    def admit(self, utime_us: int, events: int, message: Any) -> int | None:
        """Put a message stamped utime_us carrying `events` events on the line; its release time, or None if lost."""
        self.stats.received += 1
        # Both draws happen for every message, so message i gets the same jitter with or without loss.
        jitter = self._jitter() if self._jitter else 0
        if self.config.loss > 0 and self._loss_rng.random() < self.config.loss:
            self.stats.lost += 1
            return None
        nominal = utime_us + self._delay_us + jitter
        start = max(nominal, self._link_free_us)
        release = start + (math.ceil(events * self._us_per_event) if self._us_per_event else 0)
        self._link_free_us = release
        if start > nominal:
            self.stats.late += 1
            self.stats.max_wait_us = max(self.stats.max_wait_us, start - nominal)
        self._line.append((release, utime_us, message))
        return release

    def due(self, before_us: int) -> list[tuple[int, Any]]:
        """Remove and return (release time, message) of every message released before `before_us`, in order."""
        out = []
        while self._line and self._line[0][0] < before_us:
            release, utime_us, message = self._line.popleft()
            self.stats.forwarded += 1
            self.stats.added_us_total += release - utime_us
            self.stats.added_us_max = max(self.stats.added_us_max, release - utime_us)
            out.append((release, message))
        return out

    @property
    def pending(self) -> int:
        return len(self._line)


class Relay:
    """The two links of the delay line with their seeded streams."""

    def __init__(self, config: RelayConfig) -> None:
        self.config = config
        self.sensor = Link(config.sensor, config.seed, _SENSOR_STREAM)
        self.motor = Link(config.motor, config.seed, _MOTOR_STREAM)

    def stats(self) -> dict[str, dict[str, int | float]]:
        return {"sensor": self.sensor.stats.as_dict(), "motor": self.motor.stats.as_dict()}


class RelayNode:
    """The relay on an LCM bus: receives EVENTS and MOTOR, publishes them delayed when `release` is called."""

    def __init__(self, bus: Bus, relay: Relay) -> None:
        self.bus = bus
        self.relay = relay
        bus.subscribe(channels.EVENTS, EventPacket, self._on_events)
        bus.subscribe(channels.MOTOR, gapfinder.motor_command_t, self._on_motor)

    def _on_events(self, _channel: str, packet: EventPacket) -> None:
        self.relay.sensor.admit(packet.utime, packet.count, packet)

    def _on_motor(self, _channel: str, command: gapfinder.motor_command_t) -> None:
        self.relay.motor.admit(command.utime, 0, command)

    def release(self, before_us: int) -> int:
        """Publish every message due before `before_us` with its release time as utime; how many were sent."""
        sent = 0
        for link, channel in ((self.relay.sensor, channels.EVENTS_DELAYED),
                              (self.relay.motor, channels.MOTOR_DELAYED)):
            for release, message in link.due(before_us):
                message.utime = release
                self.bus.publish(channel, message)
                sent += 1
        return sent


class LinkWatch:
    """A link seen from both ends (the master subscribes to its input and output channels): the delay the line
    added to each packet (utime on the output - utime on the input, matched by sequence number), its largest and
    mean value, and the delay spikes: packets delayed more than `spike_us`.

    `sent` for every packet on the input channel, `arrived` for every first delivery on the output (the bus drops
    duplicates), in the order they reach this process: an output packet may come before its input packet (two
    senders, which the kernel does not order), it waits for it. Packets the line lost are forgotten once the
    arrivals are WATCH_WINDOW sequence numbers past them."""

    def __init__(self, spike_us: int) -> None:
        self.spike_us = spike_us
        self.arrived_count = 0
        self.added_us_max = 0
        self.added_us_total = 0
        self.spikes = 0
        self._newest_sent = -1
        self._on_line: dict[int, int] = {}  # seq -> utime on the input, oldest first
        self._early: dict[int, int] = {}  # seq -> utime on the output, for packets whose input is still to come

    def sent(self, seq: int, utime_us: int) -> None:
        self._newest_sent = max(self._newest_sent, seq)
        early = self._early.pop(seq, None)
        _forget(self._early, seq)
        if early is None:
            self._on_line[seq] = utime_us
        else:
            self._measure(early - utime_us)

    def arrived(self, seq: int, utime_us: int) -> None:
        sent = self._on_line.pop(seq, None)
        _forget(self._on_line, seq)
        if sent is not None:
            self._measure(utime_us - sent)
        elif seq > self._newest_sent:
            self._early[seq] = utime_us

    def _measure(self, added_us: int) -> None:
        self.arrived_count += 1
        self.added_us_total += added_us
        self.added_us_max = max(self.added_us_max, added_us)
        self.spikes += added_us > self.spike_us

    def figures(self) -> dict[str, int | float]:
        return {"added_us_max": self.added_us_max,
                "added_us_mean": self.added_us_total / self.arrived_count if self.arrived_count else 0.0,
                "delay_spikes": self.spikes, "delay_spike_threshold_us": self.spike_us}


def _forget(pending: dict[int, int], newest: int) -> None:
    """Drop the entries (oldest first) more than WATCH_WINDOW sequence numbers before `newest`."""
    while pending and (oldest := next(iter(pending))) < newest - WATCH_WINDOW:
        del pending[oldest]
