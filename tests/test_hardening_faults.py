"""Fault injection in distributed mode (C brain node, loopback namespace): packet loss by the relay; duplicated
packets, reordered packets and delay spikes by the fault relay; valid packets from a foreign process on the
relay's output channel and on a channel only the master reads. The master finds each while the run goes and
reports it with the exact injected figure: in summary.json (lcm_channels, per channel), or in the line that
stops the run. The same figures are read back from the run's LCM log (hardening_faults.faults_in_log).
A node killed (SIGKILL) or frozen (SIGSTOP) and malformed packets: tests/test_distributed_failure.py and
tests/test_distributed_malformed.py (the master stops within 2 s naming the node; malformed packets counted)."""

from __future__ import annotations

import threading
import time

import numpy as np

import gapfinder
from cosim import channels, lcm_bus
from cosim.config import LinkConfig
from cosim.lcm_codec import EventPacket, encode_event_packet
from cosim.metrics import OUTCOMES
from cosim.relay import Link
import distributed_runs
from hardening_faults import faults_in_log, run_options, run_with_fault_relay
from lcm_helpers import loopback_netns  # noqa: F401 (fixture)
from master_runs import config

DURATION_S = 2.0
# the lockstep run the foreign packets must stop: long enough to be still going when they come on the fastest
# machine (2 simulated seconds took less than the publisher's 0.3 s wait here); the first of them ends it
FOREIGN_RUN_S = 60.0
STEP_US = 5000


def test_relay_loss_is_reported_with_the_exact_count(tmp_path, loopback_netns):
    run = run_with_fault_relay(tmp_path, run_options(DURATION_S, ["--loss", "0.1"]), [])
    relay = run.summary["relay"]
    # the same seeded draws in this process: the count the relay must have lost
    for name, stream in (("sensor", 0), ("motor", 1)):
        link = Link(LinkConfig(loss=0.1), 3, stream)
        for k in range(relay[name]["received"]):
            link.admit(k * STEP_US, 0, None)
        assert relay[name]["lost"] == link.stats.lost > 0, (name, relay[name])
    assert run.summary["packets_lost"] == relay["sensor"]["lost"] + relay["motor"]["lost"]
    seen = faults_in_log(run.folder / "run.lcmlog")
    # every lost packet before the last one delivered is missing from the relay's output: the same draws say which
    # (the k-th packet a link received is EVENTS seq k + 1, the camera's first image being its reference; MOTOR k)
    for name, channel, stream, first in (("sensor", channels.EVENTS_DELAYED, 0, 1),
                                         ("motor", channels.MOTOR_DELAYED, 1, 0)):
        reported = run.summary["lcm_channels"][channel]
        link = Link(LinkConfig(loss=0.1), 3, stream)
        dropped = [k + first for k in range(relay[name]["received"]) if link.admit(k * STEP_US, 0, None) is None]
        assert reported["lost"] == sum(seq < reported["last_seq"] for seq in dropped) > 0, (channel, reported)
        assert reported["lost"] == seen[channel].missing, (channel, reported)
        assert reported["duplicates"] == reported["reordered"] == reported["foreign"] == 0, (channel, reported)
    assert run.summary["lcm_seq_gaps"] == {}  # nothing lost on the way to the master


def test_duplicates_reordering_and_delay_spikes_are_found_exactly(tmp_path, loopback_netns):
    # a 6 ms spike holds the next packet too (released together, then swapped); duplicates never fall on such a
    # pair, so the brain gets at most two frames' events at one time (its input capacity)
    spike_ms, spike_every, duplicate_every = 6, 40, 37
    run = run_with_fault_relay(tmp_path, run_options(DURATION_S, ["--delay-sensor", "2"]),
                               ["--duplicate-every", str(duplicate_every), "--spike-every", str(spike_every),
                                "--spike-ms", str(spike_ms), "--reorder-every", "2"])
    injected = eval(run.relay_log.rsplit("injected ", 1)[1].splitlines()[0])  # the relay's own line
    reported = run.summary["lcm_channels"]
    events, motor = reported[channels.EVENTS_DELAYED], reported[channels.MOTOR_DELAYED]
    assert injected["duplicated"]["sensor"] >= 5 and injected["spiked"] >= 5 and injected["reordered"] >= 2
    # what the master reported while the run went: exactly what was injected
    assert events["duplicates"] == injected["duplicated"]["sensor"]
    assert motor["duplicates"] == injected["duplicated"]["motor"]
    assert events["reordered"] == injected["reordered"] and motor["reordered"] == 0
    assert events["lost"] == motor["lost"] == events["foreign"] == motor["foreign"] == 0
    base_us = 2000
    assert events["added_us_max"] == base_us + spike_ms * 1000 and motor["added_us_max"] == 0
    assert events["delay_spike_threshold_us"] == base_us + 5000 and motor["delay_spikes"] == 0
    # the duplicates and late packets were expected on the relayed channels only: nothing else lost or doubled
    for channel in (channels.EVENTS, channels.MOTOR, channels.NETWORK_ACTIVITY):
        assert reported[channel]["duplicates"] == reported[channel]["lost"] == reported[channel]["reordered"] == 0
    # the run's log says the same, packet by packet
    seen = faults_in_log(run.folder / "run.lcmlog")
    logged = seen[channels.EVENTS_DELAYED]
    assert (logged.duplicates, logged.reordered, logged.missing, logged.foreign) == \
        (events["duplicates"], events["reordered"], 0, 0)
    assert seen[channels.MOTOR_DELAYED].duplicates == motor["duplicates"]
    spiked = [seq for seq, added in logged.added_us.items() if added >= base_us + spike_ms * 1000]
    delivered = max(logged.added_us)
    # every spiked packet that was released before the end (the relay admits one more than it releases then)
    assert spiked == [seq for seq in sorted(logged.added_us) if seq % spike_every == 0]  # the 40th, 80th, ...
    assert events["delay_spikes"] == len(spiked) == injected["spiked_released"] and delivered >= 390
    assert injected["spiked"] - 1 <= injected["spiked_released"] <= injected["spiked"]
    held = [seq for seq, added in logged.added_us.items() if base_us < added < base_us + spike_ms * 1000]
    assert held == [seq + 1 for seq in spiked]  # head-of-line: the packet behind each spike waited for it
    assert run.summary["outcome"] in OUTCOMES and run.summary["end_us"] > 0


def test_a_long_delay_spike_stops_the_run_naming_the_brains_input_capacity(tmp_path, loopback_netns):
    # 30 ms: six frames queue behind the spike and arrive at one time, more events at one instant than the brain
    # takes; the master stops the run with one line naming the node, the step and the cause
    try:
        run_with_fault_relay(tmp_path, run_options(DURATION_S, ["--delay-sensor", "2"]),
                             ["--spike-every", "40", "--spike-ms", "30"])
    except AssertionError as err:
        message = str(err)
    else:
        raise AssertionError("the run finished although the brain got more events at one time than it takes")
    assert "node brain failed at step" in message and "over the brain's input capacity" in message, message
    failed = list(tmp_path.glob("run*"))
    assert failed and (failed[0] / "FAILED").exists() and not (failed[0] / "summary.json").exists()


def _foreign_events(k: int) -> bytes:
    return encode_event_packet(EventPacket(utime=0, seq=900_000 + k, width=128, height=40,
                                           x=np.arange(4, dtype=np.int16), y=np.zeros(4, np.int16),
                                           polarity=np.ones(4, np.int8), dt_us=np.zeros(4, np.int32)))


def _foreign_activity(k: int) -> bytes:
    msg = gapfinder.network_activity_t()
    msg.utime_start, msg.utime_end, msg.seq = 0, 5000, 900_000 + k
    msg.num_populations, msg.population, msg.spike_count = 1, ["INT"], [7]
    return msg.encode()


def _publish_foreign(tmp_path, channel: str, packet, sent: list[int]) -> None:
    """25 packets of another run (valid, with its own sequence numbers) once the run has begun to record."""
    bus = lcm_bus.open_lcm("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".run*.partial/run.lcmlog")) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.3)
    for k in range(25):
        bus.publish(channel, packet(k))
        sent[0] += 1
        time.sleep(0.01)


def test_packets_of_a_foreign_process_on_the_same_channel_stop_the_run(tmp_path, loopback_netns):
    # another run's valid packets on EVENTS_DELAYED: the brain node sees events from the past and stops the run,
    # the master names the node and the cause; the run's log holds the foreign packets
    sent = [0]
    thread = threading.Thread(target=_publish_foreign, args=(tmp_path, channels.EVENTS_DELAYED, _foreign_events, sent))
    thread.start()
    try:
        run_with_fault_relay(tmp_path, run_options(FOREIGN_RUN_S), [])
    except AssertionError as err:
        message = str(err)
    else:
        raise AssertionError("the run finished although foreign packets reached the brain")
    finally:
        thread.join(60)
    assert "node brain failed at step" in message and "reached the brain after the interval" in message, message
    folder = next(tmp_path.glob("run*"))
    assert (folder / "FAILED").exists()
    seen = faults_in_log(next(folder.rglob("run.lcmlog")))[channels.EVENTS_DELAYED]
    assert 1 <= seen.foreign <= sent[0] == 25, seen
    # the master saw them too and says so in the line that stops the run (it is what FAILED holds)
    assert f"the master's bus saw EVENTS_DELAYED: {seen.foreign} foreign)" in message, message
    assert f"EVENTS_DELAYED: {seen.foreign} foreign" in (folder / "FAILED").read_text()


def test_packets_of_a_foreign_process_on_a_channel_only_the_master_reads_are_counted_and_dropped(
        tmp_path, loopback_netns):
    # real time (a lockstep run fails on any foreign packet): another run's NETWORK_ACTIVITY reaches only the
    # master, which counts them as foreign (sequence numbers far beyond the brain's) and keeps them out of the record
    sent = [0]
    thread = threading.Thread(target=_publish_foreign,
                              args=(tmp_path, channels.NETWORK_ACTIVITY, _foreign_activity, sent))
    thread.start()
    try:
        run = distributed_runs.run(tmp_path, "run", config(brain="c", duration_s=1.0, seed=1), brain_node="c",
                                   realtime_factor=1.0)
    finally:
        thread.join(60)
    reported = run.summary["lcm_channels"]
    activity = reported[channels.NETWORK_ACTIVITY]
    assert sent[0] == 25 and activity["foreign"] == 25, activity
    rows = run.rows("spikes.csv")
    assert len(rows) == activity["received"] - 25 > 150 and activity["lost"] == 0, activity
    assert sorted(int(row["t_start_us"]) for row in rows) == [k * STEP_US for k in range(len(rows))]
    assert all(f["foreign"] == 0 for c, f in reported.items() if c != channels.NETWORK_ACTIVITY), reported


def _unterminated(packet: bytes) -> bytes:
    """The packet with its first string's NUL dropped (length one less, the rest moved up)."""
    length = int.from_bytes(packet[8:12], "big")
    return packet[:8] + (length - 1).to_bytes(4, "big") + packet[12:12 + length - 1] + packet[12 + length:]


def test_c_brain_node_drops_foreign_protocol_packets_with_unterminated_strings(loopback_netns):
    # found by fuzz_lcm_decode: LCM's typed stubs hand such strings to the handlers, whose strcmp/printf read past
    # them (ASan: heap-buffer-overflow); the node now checks the raw packet and keeps serving
    import subprocess

    import gapfinder
    from cosim import paths
    from fuzz import fuzzing

    fuzzing.build()
    subprocess.run(["cmake", "--build", str(fuzzing.TREE), "--target", "gf_brain_node"], check=True,
                   stdout=subprocess.DEVNULL)
    url = "udpm://239.255.76.67:7667?ttl=0"
    node = subprocess.Popen([str(fuzzing.TREE / "cosim/brain_c/gf_brain_node"), "--lcm-url", url],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=paths.REPO)
    acks = []
    bus = lcm_bus.Bus(url)
    bus.subscribe(channels.STEP_ACK, gapfinder.step_ack_t, lambda _c, m: acks.append((m.node, m.step, m.run_id)))
    try:
        time.sleep(1.0)
        request, ack = gapfinder.step_request_t(), gapfinder.step_ack_t()
        request.run_id, request.step = "foreign", -3
        ack.run_id, ack.node, ack.status_text = "foreign", "relay.sensor", "x"
        for _ in range(5):
            bus.lcm.publish(channels.STEP_REQUEST, _unterminated(request.encode()))
            bus.lcm.publish(channels.STEP_ACK, _unterminated(ack.encode()))
        time.sleep(0.5)
        join = gapfinder.step_request_t()
        join.run_id, join.step = "good", -3  # JOIN of a run: the node must still answer it
        bus.lcm.publish(channels.STEP_REQUEST, join.encode())
        bus.handle_until(lambda: ("brain", -3, "good") in acks, 10)
    finally:
        node.terminate()
        _, stderr = node.communicate(timeout=20)
        bus.close()
    assert "AddressSanitizer" not in stderr and "runtime error" not in stderr, stderr[-3000:]
    assert ("brain", -3, "good") in acks and not any(run == "foreign" for _, _, run in acks), acks
