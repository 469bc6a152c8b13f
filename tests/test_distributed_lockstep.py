"""Distributed lockstep: world, relay and brain as separate processes on udpm give the in-process run, byte for
byte, with the FMU brain node (FMPy) and with the C brain node (no Python)."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

import distributed_runs
from cosim.config import BrainConfig, LinkConfig, RelayConfig
from distributed_runs import FILES
from lcm_helpers import loopback_netns  # noqa: F401 (fixture)
from master_runs import config, run
from world import World, WorldConfig


def _assert_same_run(local, remote) -> None:
    for name in FILES:
        assert remote.text(name) == local.text(name), name
    for key in ("outcome", "time_s", "end_us", "obstacle_id", "events", "events_dropped", "packets_lost",
                "motor_commands", "spikes", "clearance_centre_mean_m", "clearance_surface_mean_m", "max_distance_m",
                "path_length_m"):
        assert remote.summary[key] == local.summary[key], key


def test_fmu_brain_node_gives_the_in_process_run(tmp_path, loopback_netns):
    cfg = config(brain="fmi3", duration_s=2.0, seed=1, sensor_ms=7, motor_ms=3)
    local = run(tmp_path, "local", cfg)
    remote = distributed_runs.run(tmp_path, "remote", cfg, brain_node="python")
    _assert_same_run(local, remote)
    assert remote.summary["brain_node"] == "python/fmi3" and remote.summary["mode"] == "distributed"
    # a run that tests something: events went through the relay and the robot turned
    assert remote.summary["events"] > 1000 and len(remote.log("EVENTS_DELAYED")) > 300
    assert any(row["turning"] != "0" for row in remote.rows("motor.csv"))
    applied = [row for row in remote.rows("motor.csv") if row["applied_us"]]
    assert applied and all(int(r["applied_us"]) == int(r["computed_us"]) + 3000 for r in applied)
    # the master logged the lockstep protocol next to the data
    assert len(remote.log("STEP_REQUEST")) > 400 and len(remote.log("STEP_ACK")) > 1600


def test_c_brain_node_gives_the_in_process_direct_c_run(tmp_path, loopback_netns):
    # 10 ms steps (two frames per step, two record chunks), jitter and loss: the relay's and the brain's
    # bookkeeping must agree with the in-process master message for message
    link = LinkConfig(delay_ms=7, jitter_ms=2, jitter_distribution="exponential", loss=0.05)
    cfg = replace(config(brain="c", duration_s=2.0, seed=1, step_ms=10.0),
                  relay=RelayConfig(sensor=link, motor=LinkConfig(delay_ms=1.5, loss=0.05), seed=1))
    local = run(tmp_path, "local", cfg)
    remote = distributed_runs.run(tmp_path, "remote", cfg, brain_node="c")
    _assert_same_run(local, remote)
    assert remote.summary["brain_node"] == "c/gf_brain_node"
    assert remote.summary["packets_lost"] > 0 and remote.summary["relay"] == local.summary["relay"]
    assert any(row["turning"] != "0" for row in remote.rows("motor.csv"))
    # the C node publishes the spike list of the decision populations, as the ctypes host does
    assert sum(len(m) for m in remote.log("NETWORK_ACTIVITY")) == sum(len(m) for m in local.log("NETWORK_ACTIVITY"))


@pytest.mark.parametrize("brain_node, kind", [("c", "c"), ("python", "fmi3")])
def test_a_collision_ends_the_distributed_run_where_it_ends_in_process(tmp_path, loopback_netns, brain_node, kind):
    layout = World(WorldConfig(environment="clutter", density=0.10, seed=0)).layout
    (cx, cy), hx = layout.centre[0], layout.half[0][0]
    start = (float(cx - hx - 0.35), float(cy), 0.0)  # facing obstacle 0, 15 cm from its face
    cfg = replace(config(brain=kind, duration_s=1.0, seed=0),
                  world=WorldConfig(environment="clutter", density=0.10, seed=0, start=start))
    local = run(tmp_path, "local", cfg)
    remote = distributed_runs.run(tmp_path, "remote", cfg, brain_node=brain_node)
    assert local.summary["outcome"] == "collided" and local.summary["time_s"] < 0.5
    _assert_same_run(local, remote)
    assert remote.summary["obstacle_id"] == local.summary["obstacle_id"] == 0


def test_c_brain_node_takes_every_brain_setting_from_its_command_line(tmp_path, loopback_netns):
    brain = BrainConfig(kind="c", network="spinnaker", profile="authors", input_mode="dc", seed=4,
                        parameters={"tau_fac": 20.0})
    cfg = replace(config(duration_s=1.0, seed=4), brain=brain)
    local = run(tmp_path, "local", cfg)
    remote = distributed_runs.run(tmp_path, "remote", cfg, brain_node="c")
    _assert_same_run(local, remote)
    resolved = json.loads((remote.path / "config.json").read_text())
    assert resolved["brain_parameters"] == {"tau_fac": 20.0} and resolved["config"]["brain"]["network"] == "spinnaker"
