"""Soak, 2-minute version: a distributed real-time run (C brain node, box world) with memory sampled every 5 s:
no memory growth, no lost packets, bounded latency. Part of the default test run and so of CI (2 minutes of wall
time, little CPU); alone: .venv/bin/python -m pytest tests/test_hardening_soak.py -s.
The 30-minute soak is `.venv/bin/python tests/hardening/soak.py --minutes 30 -- --world box` (docs/hardening.md).

In the default run: what made the soak lose packets on a loaded machine, a master process starved of CPU in a
real-time run, done on purpose (SIGSTOP for 0.6 s, three times): nothing may be lost."""

from __future__ import annotations

import importlib.util
import json
import signal
import subprocess
import sys
import time

from cosim import channels, paths
from lcm_helpers import loopback_netns  # noqa: F401 (fixture)

SOAK = paths.REPO / "tests" / "hardening" / "soak.py"
_spec = importlib.util.spec_from_file_location("soak", SOAK)
soak = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(soak)  # its memory rule: one resize of LCM's ring buffer is not growth


def test_two_minute_realtime_soak_keeps_memory_flat_and_loses_nothing(tmp_path):
    proc = subprocess.run([sys.executable, str(SOAK), "--minutes", "2", "--period", "5", "--out", str(tmp_path / "soak"),
                           "--", "--world", "box"], capture_output=True, text=True, timeout=600, cwd=paths.REPO)
    print(proc.stdout)
    figures = dict(line.split(": ", 1) for line in proc.stdout.splitlines() if ": " in line)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-3000:]
    assert int(figures["memory_samples"]) >= 15
    for node in ("relay", "gf_brain_node", "world", "master"):  # the master streams its record to files: flat too
        start, end = (float(kb) for kb in figures[f"rss_{node}_kb"].split(" (")[0].split(" -> "))
        assert end - start <= max(soak.GROWTH_LIMIT_PCT / 100 * start, soak.GROWTH_LIMIT_KB), figures[f"rss_{node}_kb"]
    assert figures["packets_lost"] == "0" and figures["lcm_seq_gaps"] == "0" and figures["lcm_faults"] == "0"
    for channel in ("EVENTS", "EVENTS_DELAYED", "MOTOR", "MOTOR_DELAYED"):
        p99 = float(figures[f"latency_{channel}_ms"].split()[3])
        assert p99 < 50.0, figures[f"latency_{channel}_ms"]


def test_a_master_starved_of_cpu_in_real_time_loses_no_packet(tmp_path, loopback_netns):
    out = tmp_path / "run"
    master = subprocess.Popen([str(paths.REPO / ".venv/bin/cosim"), "run", "--mode", "realtime", "--fmi", "c",
                               "--world", "box", "--duration", "4", "--quiet", "--out", str(out)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=paths.REPO)
    try:
        deadline = time.monotonic() + 60
        while not list(tmp_path.glob(".run.*.partial/run.lcmlog")) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # FREE has gone out: the nodes run against the wall clock
        for _ in range(3):  # 0.6 s = 120 steps: every channel's messages pile up in the socket and LCM's queues
            master.send_signal(signal.SIGSTOP)
            time.sleep(0.6)
            master.send_signal(signal.SIGCONT)
            time.sleep(0.4)
        _, stderr = master.communicate(timeout=120)
    finally:
        master.send_signal(signal.SIGCONT)
        if master.poll() is None:
            master.kill()
    assert master.returncode == 0, stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["lcm_seq_gaps"] == {} and summary["packets_lost"] == 0
    assert set(summary["lcm_channels"]) == {channels.EVENTS, channels.EVENTS_DELAYED, channels.MOTOR,
                                            channels.MOTOR_DELAYED, channels.NETWORK_ACTIVITY}  # every watched one
    for channel, figures in summary["lcm_channels"].items():
        assert figures["lost"] == figures["duplicates"] == figures["foreign"] == 0, (channel, figures)
        # 200 per simulated second; the last relayed ones may still be on the line when the world ends
        assert figures["received"] >= 0.95 * 4 * 200, (channel, figures)
    # the stops happened: messages reached the master more than 0.5 s after their time
    assert summary["realtime"]["latency_ms"]["EVENTS"]["max"] > 500, summary["realtime"]["latency_ms"]
    steps = (out / "spikes.csv").read_text().count("\n") - 1
    assert steps == summary["lcm_channels"]["NETWORK_ACTIVITY"]["received"] == summary["end_us"] // 5000


def test_latency_histogram_gives_the_percentiles_to_half_a_per_cent_in_constant_memory():
    import numpy as np

    from cosim.distributed import LatencyHistogram

    rng = np.random.default_rng(5)
    late_ms = np.concatenate([rng.lognormal(0.0, 1.5, 100_000), [-0.2, 0.0, 4e5]])  # early, on time, beyond 100 s
    histogram = LatencyHistogram()
    size = histogram.counts.nbytes
    for value in late_ms:
        histogram.add(float(value))
    figures = histogram.figures()
    assert histogram.counts.nbytes == size and figures["messages"] == len(late_ms)
    assert figures["max"] == late_ms.max() and abs(figures["mean"] - late_ms.mean()) < 1e-9 * late_ms.max()
    for q in (50, 99):
        exact = np.percentile(late_ms, q, method="inverted_cdf")
        assert abs(figures[f"p{q}"] / exact - 1) < 0.005, (q, figures[f"p{q}"], exact)
