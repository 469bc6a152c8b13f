"""The shortcuts of the master's step: brains that list only the populations asked for, the raw (log)
subscription through the master bus's one memq subscription, and the camera frame handed on as an event packet."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import gapfinder
from cosim import lcm_codec
from cosim.brains import BrainOutput, CoreBrain, Events, FmuBrain
from cosim.config import BrainConfig
from cosim.lcm_bus import Bus
from cosim.master import CountingBus
from cosim.roles import motor_message, packet_of

STEP_US = 5000
CHOSEN = ("SPTC", "WTA", "MOT1", "GI")


def _bars(k: int, rng: np.random.Generator) -> Events:
    t = np.sort(rng.integers(k * STEP_US, (k + 1) * STEP_US, 900)).astype(np.int64)
    return Events(((k * 3 + rng.integers(0, 6, 900)) % 128).astype(np.int32), rng.integers(0, 40, 900).astype(np.int32),
                  rng.integers(0, 2, 900).astype(np.int32), t)


@pytest.mark.parametrize("make", [lambda: FmuBrain(BrainConfig(kind="fmi3", seed=5), capacity=700, spike_list=16384),
                                  lambda: CoreBrain(BrainConfig(kind="c", seed=5), capacity=2000)],
                         ids=["fmi3", "c"])
def test_a_brain_asked_for_some_populations_lists_exactly_their_spikes(make, build_dir):
    every, some = make(), make()
    some.record_only(CHOSEN)
    wanted = np.array([p in CHOSEN for p in some.populations])
    rng = np.random.default_rng(4)
    try:
        kept = dropped = 0
        for k in range(40):  # capacity 700 < 900 events: steps split over several doSteps for the FMU
            events = _bars(k, rng)
            assert every.step(k * STEP_US, (k + 1) * STEP_US, events) == some.step(k * STEP_US, (k + 1) * STEP_US,
                                                                                   events)
            assert np.array_equal(every.spike_counts(), some.spike_counts())
            a, b = every.recorded_spikes(), some.recorded_spikes()
            keep = wanted[a.population]
            for field in ("t_us", "population", "neuron"):
                assert np.array_equal(getattr(a, field)[keep], getattr(b, field))
                assert getattr(a, field).dtype == getattr(b, field).dtype
            kept, dropped = kept + int(keep.sum()), dropped + int((~keep).sum())
        assert kept > 50 and dropped > 1000  # both kinds occur
    finally:
        every.close()
        some.close()


def test_raw_subscribers_see_every_packet_once_after_the_decoded_ones():
    for bus in (CountingBus("memq://"), Bus("memq://")):
        order: list[str] = []
        bus.subscribe("MOTOR", gapfinder.motor_command_t, lambda _c, msg: order.append(f"decoded {msg.seq}"))
        bus.subscribe_raw(lambda channel, data: order.append(f"raw {channel} {len(data)}"))
        own = motor_message(5000, 0, BrainOutput(0.3, 0.5, 1, 2, 40.0))
        bus.publish("MOTOR", own)
        bus.lcm.publish("OTHER", b"\x01\x02")  # any channel, undecoded
        for _ in range(2):
            bus.handle(1.0)
        size = len(lcm_codec.encode(own))
        assert order == ["decoded 0", f"raw MOTOR {size}", "raw OTHER 2"], type(bus).__name__
        bus.close()


def test_a_camera_frame_becomes_the_event_packet_of_the_same_fields():
    from world.events import EventFrame

    assert EventFrame._fields == tuple(f.name for f in dataclasses.fields(lcm_codec.EventPacket))
    x, y = np.array([3, 7], np.int16), np.array([1, 2], np.int16)
    frame = EventFrame(utime=5000, seq=1, sensor_id=0, width=128, height=40, dropped=4, x=x, y=y,
                       polarity=np.array([1, 0], np.int8), dt_us=np.zeros(2, np.int32))
    packet = packet_of(frame)
    assert (packet.utime, packet.seq, packet.width, packet.height, packet.dropped, packet.count) == (5000, 1, 128, 40,
                                                                                                   4, 2)
    assert packet.x is x and packet.y is y
