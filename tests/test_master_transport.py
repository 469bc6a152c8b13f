"""The master's bus: LCM udpm (in a loopback-only network namespace) gives exactly the memq run; a run log plays
back onto udpm."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import lcm

from cosim import lcm_bus
from cosim.netns import loopback_namespace
from master_runs import config, run

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"


def test_udpm_lockstep_equals_memq(tmp_path):
    memq = run(tmp_path, "memq", config(duration_s=1.0, sensor_ms=7, motor_ms=3))
    with loopback_namespace():
        udpm = run(tmp_path, "udpm", config(duration_s=1.0, sensor_ms=7, motor_ms=3, transport="udpm",
                                            lcm_url=URL))
    for name in ("trajectory.csv", "motor.csv", "spikes.csv"):
        assert udpm.text(name) == memq.text(name), name
    assert udpm.log("EVENTS_DELAYED") == memq.log("EVENTS_DELAYED")
    assert len(udpm.log("EVENTS")) == 200


def test_replay_to_lcm_plays_the_run_log_onto_udpm(tmp_path):
    r = run(tmp_path, "short", config(duration_s=0.5))
    with loopback_namespace():
        bus = lcm.LCM(URL)
        received: list[bytes] = []
        # the project's queue depth: LCM's default of 30 drops packets when this thread is late under load
        bus.subscribe("EVENTS_DELAYED", lambda _c, data: received.append(data)).set_queue_capacity(
            lcm_bus.QUEUE_CAPACITY)
        stop = threading.Event()

        def listen() -> None:
            while not stop.is_set():
                bus.handle_timeout(50)

        listener = threading.Thread(target=listen)
        listener.start()
        try:
            done = subprocess.run([sys.executable, "-m", "cosim.cli", "replay", str(r.path / "run.lcmlog"),
                                   "--to-lcm", "--speed", "5", "--lcm-url", URL], capture_output=True, text=True,
                                  timeout=60)
            time.sleep(0.2)
        finally:
            stop.set()
            listener.join()
    assert done.returncode == 0, done.stderr
    assert received == r.log("EVENTS_DELAYED")
    assert len(received) == 99
