"""`cosim log` records with lcm-logger and stops cleanly on SIGINT/SIGTERM; the log reads back with
lcm.EventLog and replays with lcm-logplayer (play_log) to subscribers that get the same packets in order."""

from __future__ import annotations

import signal
import subprocess
import time

import lcm
import pytest

from cosim import channels, lcm_bus, lcm_codec, paths
from cosim.benchmarks import lcm as bench
from cosim.commands import lcmlog
from cosim.errors import UserError
from lcm_helpers import loopback_netns, robot_state  # noqa: F401 (fixture)

COSIM = str(paths.REPO / ".venv/bin/cosim")
URL = lcm_bus.DEFAULT_URL
PACKETS = 500


def start_logger(log, *extra: str) -> subprocess.Popen:
    proc = subprocess.Popen([COSIM, "log", str(log), "--lcm-url", URL, *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    # The logger is recording once a probe message reaches its (temporary) file.
    partial = log.with_name(f".{log.name}.part")
    publisher = lcm_bus.open_lcm(URL)
    deadline = time.monotonic() + 15
    while not (partial.exists() and partial.stat().st_size > 0):
        assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read() if proc.poll() else "slow"
        publisher.publish("LOG_PROBE", b"probe")
        time.sleep(0.05)
    return proc


def stop(proc: subprocess.Popen, sig: int) -> tuple[int, str, str]:
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=15)
    return proc.returncode, out, err


def publish_run(publisher: lcm.LCM) -> list[tuple[str, bytes]]:
    """PACKETS event packets and robot states at about 400 Hz (twice the camera's rate: UDP receivers on a busy
    2-core machine keep up); returns what was sent, in order."""
    sent = []
    for seq in range(PACKETS):
        for channel, data in ((channels.EVENTS, lcm_codec.encode_event_packet(bench.pattern_packet(seq))),
                              (channels.ROBOT_STATE, robot_state(seq).encode())):
            publisher.publish(channel, data)
            sent.append((channel, data))
        time.sleep(0.0025)
    return sent


def read_log(path, wanted=(channels.EVENTS, channels.ROBOT_STATE)) -> list[tuple[str, bytes, int]]:
    log = lcm.EventLog(str(path), "r")
    try:
        return [(e.channel, e.data, e.timestamp) for e in log if e.channel in wanted]
    finally:
        log.close()


def test_log_read_back_and_replayed_in_order(loopback_netns, tmp_path):
    path = tmp_path / "run.lcmlog"
    proc = start_logger(path)
    sent = publish_run(lcm_bus.open_lcm(URL))
    time.sleep(0.3)  # the logger flushes every 100 ms
    status, out, err = stop(proc, signal.SIGINT)
    assert status == 0, err
    assert f"log: {path} (" in out and not path.with_name(f".{path.name}.part").exists()

    logged = read_log(path)
    recorded = [(c, d) for c, d, _ in logged]
    # udpm is UDP: a logger starved of CPU on a busy 2-core machine may miss packets. What it wrote must be what
    # was sent, in order, with at most a few percent missing; from the log on, everything is exact.
    remaining = iter(sent)
    assert all(packet in remaining for packet in recorded), "the log holds a packet not sent, or out of order"
    assert len(recorded) >= 0.95 * len(sent), f"the logger missed {len(sent) - len(recorded)} of {len(sent)}"
    # LCM stamps each packet with the wall clock at reception; under load on this virtual machine consecutive
    # stamps were once seen 16 us out of order, so the order is checked to within 1 ms
    stamps = [t for _, _, t in logged]
    assert all(b >= a - 1000 for a, b in zip(stamps, stamps[1:])), "receive stamps out of order by more than 1 ms"
    assert stamps[-1] - stamps[0] >= 0.9 * PACKETS * 2500, "the stamps do not span the publishing time"

    # replay with lcm-logplayer (selected channels) to a Python subscriber: the log's packets, in the log's order
    replayed: list[tuple[str, bytes]] = []
    subscriber = lcm_bus.open_lcm(URL)
    subscriber.subscribe(".*", lambda channel, data: replayed.append((channel, data))).set_queue_capacity(
        lcm_bus.QUEUE_CAPACITY)  # LCM's default queue of 30 drops packets when this process is starved of CPU
    player = subprocess.Popen(lcmlog.player_command(path, URL, speed=1.0, channels="EVENTS|ROBOT_STATE"),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 20
    while len(replayed) < len(recorded) and time.monotonic() < deadline:
        subscriber.handle_timeout(100)
    assert player.wait(timeout=10) == 0
    assert replayed == recorded

    # play_log (what `cosim replay` uses) to the C subscriber: every logged packet, contents intact, and exactly
    # the sequence gaps the log itself has
    logged_seqs = [lcm_codec.decode_event_packet(d).seq for c, d in recorded if c == channels.EVENTS]
    log_gaps = sum(b != a + 1 for a, b in zip(logged_seqs, logged_seqs[1:]))
    with bench.CSubscriber(URL, len(logged_seqs)) as c_sub:
        assert lcmlog.play_log(path, URL, speed=4.0, channels=channels.EVENTS) == 0
        traffic = c_sub.finish()
    assert (traffic.received, traffic.seq_gaps, traffic.corrupt, traffic.malformed) == (len(logged_seqs), log_gaps, 0, 0)
    assert (traffic.first_seq, traffic.last_seq) == (logged_seqs[0], logged_seqs[-1])


def test_log_stops_cleanly_on_sigterm_and_refuses_to_overwrite(loopback_netns, tmp_path):
    path = tmp_path / "short.lcmlog"
    proc = start_logger(path, "--channels", "LOG_PROBE|EVENTS")
    publisher = lcm_bus.open_lcm(URL)
    for seq in range(20):
        publisher.publish(channels.EVENTS, lcm_codec.encode_event_packet(bench.pattern_packet(seq)))
        publisher.publish(channels.ROBOT_STATE, robot_state(seq).encode())  # not selected: not logged
    time.sleep(0.3)
    status, out, err = stop(proc, signal.SIGTERM)
    assert status == 0, err
    logged = read_log(path)
    assert [c for c, _, _ in logged] == [channels.EVENTS] * 20
    assert [lcm_codec.decode_event_packet(d).seq for _, d, _ in logged] == list(range(20))

    again = subprocess.run([COSIM, "log", str(path), "--duration", "1"], capture_output=True, text=True, timeout=30)
    assert again.returncode == 2
    assert again.stderr.strip() == f"cosim log: error: log file {path} exists: pass --force to overwrite it"
    assert read_log(path) == logged


def test_play_log_rejects_bad_arguments(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        lcmlog.play_log(tmp_path / "missing.lcmlog")
    (tmp_path / "x.lcmlog").write_bytes(b"")
    with pytest.raises(UserError, match=r"replay speed must be > 0 \(got 0\)"):
        lcmlog.play_log(tmp_path / "x.lcmlog", speed=0)
