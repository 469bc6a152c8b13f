"""Every closed-loop experiment's --quick sweep really runs (FMU brain, MuJoCo world, LCM master) on one Dask
cluster, and its analysis gives values that follow from the set-up; a sweep's run folder is what `cosim run`
writes for the same configuration."""

from __future__ import annotations

import json
import logging
import subprocess
import sys

import numpy as np
import pytest

from cosim.experiments import run_experiment
from cosim.sweep import TIMING_FIELDS, read_table

NRP_TOP_SPEED_AU_S = 0.354 / 0.4   # 1 m/s command through the NRP plant gain


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address="127.0.0.1:0", host="127.0.0.1",
                      silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address


def _run(name, tmp_path, scheduler):
    out = tmp_path / name
    result, headline = run_experiment(name, out, "quick", scheduler=scheduler, progress=False)
    assert not result.failed, [r.error for r in result.failed]
    assert headline["runs_finished"] == headline["runs_planned"] > 0
    assert json.loads((out / "results.json").read_text()) == headline
    return out, result, headline


def _png(path):
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_clutter(tmp_path, scheduler):
    out, result, headline = _run("clutter", tmp_path, scheduler)
    runs = {r["run_id"]: r for r in read_table(out / "clutter_runs.csv")}
    assert set(runs) == {"adaptive-000-n84", "adaptive-001-n250", "adaptive-002-n416", "fixed-000-n84",
                         "fixed-002-n416"}
    for r in runs.values():   # the JPEG pixel count is about twice the covered fraction (spec appendix A)
        assert 1.9 < float(r["density_paper"]) / float(r["density_true"]) < 2.5
        assert float(r["speed_au_s"]) <= NRP_TOP_SPEED_AU_S * 1.001
    assert runs["fixed-002-n416"]["density_true"] == runs["adaptive-002-n416"]["density_true"]   # paired layouts
    true_400 = float(runs["adaptive-002-n416"]["density_true"])
    assert true_400 == pytest.approx(1 - np.exp(-416 / 2500), abs=0.01)
    a = headline["adaptive"]
    assert a["runs"] == 3 and len(a["success_bins"]) == 12 and sum(a["outcomes"].values()) == 3
    assert a["success_authors_mean_12_bins"] <= a["success_pooled"]   # empty windows count as 0
    for name in ("clutter_success.png", "clutter_event_time_adaptive.png", "clutter_clearance.png",
                 "clutter_max_distance.png", "clutter_velocity.png"):
        _png(out / name)


def test_delay(tmp_path, scheduler):
    out, result, headline = _run("delay", tmp_path, scheduler)
    table = {r["run_id"]: r for r in read_table(out / "table.csv")}
    added = {k: (float(v["relay.sensor.added_us_mean"]), float(v["relay.motor.added_us_mean"]))
             for k, v in table.items()}
    assert added["d30-none-0ms-000"] == (0.0, 0.0)
    assert added["d30-sensor-200ms-000"] == (200000.0, 0.0)
    assert added["d30-motor-200ms-000"] == (0.0, 200000.0)
    assert added["d30-both-200ms-000"] == (100000.0, 100000.0)
    curves = headline["curves"]["0.3"]
    assert set(curves) == {"sensor", "motor", "both"}
    for path, points in curves.items():
        assert [p["delay_ms"] for p in points] == [0.0, 200.0]
        for p in points:   # one run per point: its success is that run's outcome, its interval Wilson's of 1 run
            run_id = "d30-none-0ms-000" if p["delay_ms"] == 0 else f"d30-{path}-200ms-000"
            collided = json.loads((out / "runs" / run_id / "summary.json").read_text())["outcome"] == "collided"
            assert (p["runs"], p["collisions"], p["success"]) == (1, int(collided), float(not collided)), run_id
            assert p["success_ci95"] == pytest.approx([0.0, 0.79345] if collided else [0.20655, 1.0], abs=1e-5)
    motor = read_table(out / "runs" / "d30-none-0ms-000" / "motor.csv")
    turning = sum(row["turning"] != "0" for row in motor) / len(motor)
    assert 0 < turning < 1 and curves["both"][0]["turning_fraction"] == turning
    # pooled over the paths: d = 0 is one run, d = 200 ms the three paths' runs
    assert [(p["delay_ms"], p["runs"]) for p in headline["pooled_over_paths"]["0.3"]] == [(0.0, 1), (200.0, 3)]
    # the same layout at every delay and path: one obstacle count, one seed
    configs = [json.loads((out / "runs" / k / "config.json").read_text()) for k in table]
    assert len({c["obstacles"] for c in configs}) == 1 and len({c["config"]["world"]["seed"] for c in configs}) == 1
    _png(out / "delay_sensitivity.png")


def test_walled_environments(tmp_path, scheduler):
    out, _, gaps = _run("gaps", tmp_path, scheduler)
    assert [row["width_au"] for row in gaps["crossing"]["large"]] == [5.0, 12.5]
    for run in (out / "runs").iterdir():
        x, y = _xy(run)
        assert np.all((x > -11) & (x < 5) & (np.abs(y) < 8))   # the walls hold the robot
    _png(out / "gaps_crossing.png")

    out, _, tunnels = _run("tunnels", tmp_path, scheduler)
    for width, row in tunnels["widths"].items():
        assert row["runs"] == 1 and 0 < row["speed_au_s"] <= NRP_TOP_SPEED_AU_S * 1.001
        assert row["mean_abs_y_au"] < float(width) / 2 / 0.4
    _png(out / "tunnels_trajectories.png")

    out, _, narrowing = _run("narrowing", tmp_path, scheduler)
    assert narrowing["by_n_connect"]["4"]["x_min_m"][0] < 1.0   # it drove down the corridor
    assert narrowing["by_n_connect"]["4"]["smallest_passable_angle_deg"] == pytest.approx(19.8)

    out, _, box = _run("box", tmp_path, scheduler)
    for config in ("adaptive", "fixed2.5"):
        c = box["by_config"][config]
        assert 0 <= c["edge_clearance_min_au"] <= c["edge_clearance_mean_au"] < 7.25

    out, _, robot = _run("robot_corridor", tmp_path, scheduler)
    config = json.loads((out / "runs" / "corridor-m0ms-r0" / "config.json").read_text())["config"]
    assert config["brain"]["network"] == "spinnaker" and config["world"]["robot"]["gains"] == "nominal"
    camera = config["world"]["camera"]
    assert (camera["width"], camera["height"], camera["hfov_deg"], camera["sensor_roll_deg"]) == (128, 128, 60.0, 90)
    assert set(robot["groups"]) == {"corridor-0ms", "control-0ms"}
    corridor = robot["groups"]["corridor-0ms"]
    assert corridor["through_20cm"] == corridor["through_40cm"] == 1   # run 0 drives through the corridor
    assert 0.5 < corridor["sd_y_cm"][0] < 8.0 and abs(corridor["mean_y_cm"][0]) < 15.0
    assert robot["groups"]["control-0ms"]["through_40cm"] == 0


def _xy(run):
    data = np.genfromtxt(run / "trajectory.csv", delimiter=",", names=True)
    return data["x"], data["y"]


def test_a_sweep_run_folder_is_what_cosim_run_writes(tmp_path, scheduler):
    out, result, _ = _run("tunnels", tmp_path, scheduler)
    job = next(r for r in result.records if r.run_id == "w6-r0")
    seed = job.params["seed"]
    single = tmp_path / "single"
    done = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--world", "corridor", "--seed", str(seed),
                           "--plant", "nrp", "--duration", "4", "--out", str(single), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    swept = out / "runs" / "w6-r0"
    assert sorted(p.name for p in swept.iterdir()) == sorted(p.name for p in single.iterdir() if p.name != "run.lcmlog")
    assert (swept / "trajectory.csv").read_bytes() == (single / "trajectory.csv").read_bytes()
    assert (swept / "motor.csv").read_bytes() == (single / "motor.csv").read_bytes()
    a, b = (json.loads((p / "summary.json").read_text()) for p in (swept, single))
    clock = {*TIMING_FIELDS, "run_id"}
    assert {k: v for k, v in a.items() if k not in clock} == {k: v for k, v in b.items() if k not in clock}
