"""The master's bus on memq: its own packets come back as the published objects, anything else is decoded and
validated; an event packet sent again with a new utime is exactly the packet encoded anew."""

from __future__ import annotations

import dataclasses

import numpy as np

import gapfinder
from cosim import lcm_codec
from cosim.master import CountingBus
from cosim.roles import motor_message
from cosim.brains import BrainOutput


def _packet(utime: int, n: int = 5) -> lcm_codec.EventPacket:
    rng = np.random.default_rng(utime)
    return lcm_codec.EventPacket(utime=utime, seq=utime // 5000, width=128, height=40, dropped=2,
                                 x=rng.integers(0, 128, n).astype(np.int16), y=rng.integers(0, 40, n).astype(np.int16),
                                 polarity=rng.integers(0, 2, n).astype(np.int8),
                                 dt_us=-rng.integers(0, 5000, n).astype(np.int32))


def _raw(bus: CountingBus) -> list[tuple[str, bytes]]:
    seen: list[tuple[str, bytes]] = []
    bus.lcm.subscribe(".*", lambda channel, data: seen.append((channel, data)))
    return seen


def test_own_messages_arrive_as_published_and_foreign_ones_are_validated():
    bus = CountingBus("memq://")
    got: list[object] = []
    bus.subscribe("MOTOR", gapfinder.motor_command_t, lambda _c, msg: got.append(msg))
    stats = bus.stats["MOTOR"]
    own = motor_message(5000, 0, BrainOutput(0.3, 0.5, 1, 2, 40.0))
    foreign = motor_message(10000, 1, BrainOutput(0.2, -0.5, -1, 3, 10.0))
    later = motor_message(15000, 2, BrainOutput(0.1, 0.0, 0, -1, 5.0))
    bus.publish("MOTOR", own)
    bus.lcm.publish("MOTOR", foreign.encode())       # published past the master's bus: decoded
    bus.lcm.publish("MOTOR", foreign.encode()[:-3])  # truncated: dropped and counted
    bus.publish("MOTOR", own)                        # the same object again: its own, a duplicate seq (dropped)
    bus.publish("MOTOR", later)
    bus.exchange(lambda: stats.received + stats.malformed >= 5, 1.0)
    assert len(got) == 3 and got[0] is own and got[2] is later
    assert got[1] is not foreign and (got[1].utime, got[1].seq, got[1].yaw_rate) == (10000, 1, -0.5)
    assert (stats.received, stats.duplicates, stats.malformed, stats.malformed_by_kind) == (4, 1, 1, {"truncated": 1})
    assert bus.published == 3
    bus.close()


def test_a_packet_sent_again_with_a_new_utime_is_the_packet_encoded_anew(monkeypatch):
    encoded: list[int] = []
    encode = lcm_codec.encode
    monkeypatch.setattr(lcm_codec, "encode", lambda msg: encoded.append(msg.utime) or encode(msg))
    bus = CountingBus("memq://")
    seen = _raw(bus)
    packet = _packet(5000)
    bus.publish("EVENTS", packet)
    packet.utime = 12_345  # what the relay does before EVENTS_DELAYED
    bus.publish("EVENTS_DELAYED", packet)
    packet.x = packet.x[::-1].copy()  # other contents: encoded anew
    bus.publish("EVENTS_DELAYED", packet)
    empty = dataclasses.replace(_packet(0, n=0), utime=7)
    bus.publish("EVENTS", empty)
    empty.utime, empty.dropped = 8, 9
    bus.publish("EVENTS_DELAYED", empty)
    bus.exchange(lambda: len(seen) >= 5, 1.0)
    assert encoded == [5000, 12_345, 7, 8]  # the first EVENTS_DELAYED reused the bytes of EVENTS
    assert [c for c, _ in seen] == ["EVENTS", "EVENTS_DELAYED", "EVENTS_DELAYED", "EVENTS", "EVENTS_DELAYED"]
    assert seen[1][1] == lcm_codec.encode(dataclasses.replace(packet, x=packet.x[::-1])) != seen[0][1]
    assert seen[2][1] == lcm_codec.encode(packet)
    assert lcm_codec.decode_event_packet(seen[1][1]).utime == 12_345
    decoded = lcm_codec.decode_event_packet(seen[4][1])
    assert (decoded.utime, decoded.dropped, decoded.count) == (8, 9, 0)
    bus.close()
