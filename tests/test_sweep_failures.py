"""Failed runs (an exception, a worker that dies) are recorded with their error and the sweep goes on; the sweep
folder refuses a conflicting plan and a second driver; a sweep runs the same on a Dask cluster given by address."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import cloudpickle
import pytest

from cosim.errors import UserError
from cosim.experiments import semd
from cosim.rundir import FAILED, SUMMARY
from cosim.sweep import LOCK_FILE, Job, read_table, run_sweep

cloudpickle.register_pickle_by_value(sys.modules[__name__])   # the workers need the fault injector below


def _die(config, folder):
    """Fault injection: the worker process dies in the middle of the run (as a segfault would end it)."""
    folder.write_text("started", "")
    os._exit(3)


def _jobs() -> list[Job]:
    ok = semd.plan("quick")[:2]
    bad = replace(ok[0].config, camera="pinhole")   # CameraConfig rejects it inside the run
    return [ok[0], Job("crash", {"kind": "crash"}, None, _die), Job("bad-camera", {"kind": "bad"}, bad, semd.record),
            ok[1]]


def test_failures_are_recorded_and_the_sweep_goes_on(tmp_path):
    result = run_sweep(_jobs(), tmp_path, workers=2, progress=False)
    state = {r.run_id: r for r in result.records}
    assert [r.status for r in result.records] == ["finished", "failed", "failed", "finished"]
    assert state["crash"].error.startswith("worker crashed: KilledWorker")
    assert state["bad-camera"].error == ("UserError: camera.model must be one of nrp, dvs (got 'pinhole')")
    runs = tmp_path / "runs"
    assert (runs / "bad-camera" / FAILED).read_text().strip() == state["bad-camera"].error
    assert (runs / "crash" / FAILED).read_text().startswith("worker crashed")
    assert not [p for p in runs.iterdir() if p.name.startswith(".")]
    for r in result.finished:
        assert (runs / r.run_id / SUMMARY).exists() and r.summary["pd_rate_hz"] > 0
    table = read_table(tmp_path / "table.csv")
    assert [row["status"] for row in table] == ["finished", "failed", "failed", "finished"]
    assert table[2]["error"] == state["bad-camera"].error

    again = run_sweep(_jobs(), tmp_path, workers=1, progress=False)   # failures stay recorded
    assert again.ran == 0 and [r.status for r in again.records] == [r.status for r in result.records]
    retried = run_sweep(_jobs()[2:], tmp_path, workers=1, retry_failed=True, progress=False)
    assert retried.ran == 1 and retried.records[0].status == "failed"


def test_the_sweep_folder_guards_its_plan(tmp_path):
    jobs = semd.plan("quick")[:1]
    run_sweep(jobs, tmp_path, workers=1, progress=False)
    peek = run_sweep(semd.plan("quick")[:2], tmp_path, workers=1, progress=False, execute=False)   # analyse only
    assert peek.ran == 0 and [r.status for r in peek.records] == ["finished", "pending"]
    assert [row["status"] for row in read_table(tmp_path / "table.csv")] == ["finished", "pending"]
    changed = [replace(jobs[0], params={**jobs[0].params, "lux": 50.0})]
    with pytest.raises(UserError, match="holds a different sweep: run dvs-f1-pd-c1-lux5000-r0"):
        run_sweep(changed, tmp_path, workers=1, progress=False)
    with pytest.raises(UserError, match="run ids must be unique"):
        run_sweep(jobs + jobs, tmp_path / "dup", workers=1, progress=False)
    with pytest.raises(UserError, match="run_id must be letters"):
        Job("../escape", {}, None)
    with pytest.raises(UserError, match="--workers must be a positive integer"):
        run_sweep(jobs, tmp_path, workers=0, progress=False)
    with open(tmp_path / LOCK_FILE, "a+") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(UserError, match="in use by another sweep"):
            run_sweep(jobs, tmp_path, workers=1, progress=False)


def test_cli_rejects_bad_options_in_one_line(tmp_path):
    cmd = [sys.executable, "-m", "cosim.cli", "experiment", "semd", "--quick", "--out", str(tmp_path / "x")]
    for extra, message in ((["--runs", "0"], "--runs must be a positive integer (got 0)"),
                           (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "cannot be used with --scheduler")):
        done = subprocess.run(cmd + extra, capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1


def test_a_sweep_runs_on_a_cluster_given_by_address(tmp_path):
    bin_dir = Path(sys.executable).parent
    port = 20000 + os.getpid() % 20000
    address = f"tcp://127.0.0.1:{port}"
    scheduler = subprocess.Popen([bin_dir / "dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([bin_dir / "dask", "worker", address, "--nworkers", "2", "--nthreads", "1",
                               "--host", "127.0.0.1", "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        while True:   # wait until both workers have joined
            try:
                with Client(address, timeout="2s") as client:
                    if len(client.scheduler_info()["workers"]) == 2:
                        break
            except OSError:
                pass
            assert time.monotonic() < deadline, "the Dask cluster did not come up"
            time.sleep(0.2)
        jobs = semd.plan("quick")
        remote = run_sweep(jobs, tmp_path / "remote", scheduler=address, progress=False)
        local = run_sweep(jobs, tmp_path / "local", workers=1, progress=False)
        assert len(remote.finished) == len(local.finished) == len(jobs)
        assert (tmp_path / "remote" / "table.csv").read_bytes() == (tmp_path / "local" / "table.csv").read_bytes()
    finally:
        for proc in (worker, scheduler):
            proc.terminate()
            proc.wait(timeout=30)
