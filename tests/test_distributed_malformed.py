"""Malformed packets on the brain node's input never stop it: each is counted and dropped, and the run is still
the in-process run byte for byte (C brain node: checked before the generated decoder; FMU node: the validated
Python decoder). A well-formed message that does not belong to the run fails it rather than changing it."""

from __future__ import annotations

import struct

import numpy as np
import pytest

import gapfinder
from cosim import channels, distributed, lcm_bus
from cosim.lcm_codec import EventPacket, encode_event_packet
from cosim.rundir import RunFolder
from distributed_runs import FILES
from lcm_helpers import loopback_netns  # noqa: F401 (fixture)
from master_runs import config, run

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"


def malformed_packets() -> list[bytes]:
    good = encode_event_packet(EventPacket(utime=0, seq=0, width=128, height=40, x=np.arange(3, dtype=np.int16),
                                           y=np.zeros(3, np.int16), polarity=np.ones(3, np.int8),
                                           dt_us=np.zeros(3, np.int32)))
    count_at = 8 + 8 + 8 + 2 + 2 + 2
    huge = good[:count_at] + struct.pack(">i", 1_000_000) + good[count_at + 4:]
    negative = good[:count_at] + struct.pack(">i", -5) + good[count_at + 4:]
    motor = gapfinder.motor_command_t()
    motor.winner = -1
    return [good[:-5], huge, negative, motor.encode(), b"", good + b"\0"]  # truncated .. trailing byte


def _run_injecting(tmp_path, cfg, brain_node: str, packets: list[tuple[str, bytes]]):
    """A distributed run; once it has stepped 0.25 s the packets go out on the bus (from this process, the
    master's, between two steps)."""
    publisher = lcm_bus.open_lcm(URL)

    def progress(t_us: int) -> None:
        if t_us == 250_000:
            for channel, data in packets:
                publisher.publish(channel, data)

    with RunFolder(tmp_path / "remote") as folder:
        result = distributed.run(cfg, folder, distributed.NodeOptions(brain_node=brain_node), progress)
        folder.finish(result.summary)
    return result.summary


@pytest.mark.parametrize("brain_node, kind", [("c", "c"), ("python", "fmi3")])
def test_malformed_event_packets_are_counted_and_change_nothing(tmp_path, loopback_netns, brain_node, kind):
    cfg = config(brain=kind, duration_s=1.0, seed=1, sensor_ms=7)
    local = run(tmp_path, "local", cfg)
    garbage = [(channels.EVENTS_DELAYED, data) for data in malformed_packets() * 3]
    summary = _run_injecting(tmp_path, cfg, brain_node, garbage)
    for name in FILES:
        assert (tmp_path / "remote" / name).read_text() == local.text(name), name
    assert summary["malformed"] == {"brain": {channels.EVENTS_DELAYED: len(garbage)}} and len(garbage) == 18


def test_a_foreign_frame_on_the_bus_fails_the_lockstep_run_instead_of_changing_it(tmp_path, loopback_netns):
    # another world's frame on the same group, its sequence number far beyond this world's: the master and the
    # relay count it as foreign and drop it, and the run fails (what else reached the nodes cannot be told)
    foreign = [(channels.EVENTS, encode_event_packet(EventPacket(utime=10**9, seq=10**6)))]
    with pytest.raises(RuntimeError, match=r"^packets of another process reached the lockstep run: master EVENTS 1, "
                                           r"relay EVENTS 1$"):
        _run_injecting(tmp_path, config(brain="c", duration_s=1.0), "c", foreign)
    assert (tmp_path / "remote" / "FAILED").read_text().startswith("RuntimeError: packets of another process")
