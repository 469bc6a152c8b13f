"""Real-time mode: the node processes run free against the wall clock at the requested factor, and the run
reports the latency the real system adds (transport, scheduling, computation) on every path."""

from __future__ import annotations

import json

import pytest

from cosim import channels
import distributed_runs
from lcm_helpers import loopback_netns  # noqa: F401 (fixture)
from master_runs import config


@pytest.mark.parametrize("factor, duration_s", [(1.0, 1.0), (0.5, 0.5)])  # slower than real time too
def test_real_time_run_is_paced_to_the_wall_clock_and_measures_the_added_latency(tmp_path, loopback_netns,
                                                                                  factor, duration_s):
    cfg = config(brain="c", duration_s=duration_s, seed=1, sensor_ms=7, motor_ms=3)
    r = distributed_runs.run(tmp_path, "rt", cfg, brain_node="c", realtime_factor=factor)
    s = r.summary
    assert s["mode"] == "realtime" and s["outcome"] == "timed_out" and s["brain_node"] == "c/gf_brain_node"
    paced_s = duration_s / factor
    # from simulated 0 to the world's last frame: the pace plus at most the world's lag on its last frame
    assert paced_s <= s["wall_s"] < paced_s + 0.25, s["wall_s"]
    frames = round(duration_s * 200)
    # nothing waits for a slow receiver in real time: on a loaded machine this process may miss a few messages
    # (counted in lcm_seq_gaps), never more than a few per cent here
    missed = sum(s["lcm_seq_gaps"].values())
    rows = r.rows("trajectory.csv")
    assert rows[0]["t_us"] == "0" and frames + 1 - missed <= len(rows) <= frames + 1  # t = 0 and every frame
    rt = s["realtime"]
    assert rt["factor"] == factor
    # the latency of every path: camera, relay (both ways) and brain
    assert set(rt["latency_ms"]) == {channels.EVENTS, channels.EVENTS_DELAYED, channels.MOTOR, channels.MOTOR_DELAYED}
    for channel, figures in rt["latency_ms"].items():
        # every message arrives after its time stamp (never early), and well within the run
        assert figures["messages"] > 0.8 * frames, (channel, figures)
        assert 0 < figures["p50"] <= figures["p99"] <= figures["max"] < 1000 * paced_s, (channel, figures)
    late = rt["commands_late"]
    applied = [row for row in r.rows("motor.csv") if row["applied_us"]]
    assert late["of"] >= len(applied) > 0.8 * frames and 0 <= late["late"] <= late["of"]
    # on time, a command acts exactly its motor delay after it was computed; a late one acts later, never earlier
    gaps = [int(row["applied_us"]) - int(row["computed_us"]) for row in applied]
    assert min(gaps) == 3000 and sum(g > 3000 for g in gaps) <= late["late"]
    assert s["events"] > 1000 and json.loads((r.path / "config.json").read_text())["run_id"] == "rt"
