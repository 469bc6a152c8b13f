"""`cosim run` / `cosim replay` from the shell: bad input gets one line and exit 2; a run folder only ever appears
finished or marked failed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.rundir import RunFolder, status

COSIM = [sys.executable, "-m", "cosim.cli"]


def _cosim(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(COSIM + list(argv), capture_output=True, text=True, cwd=cwd, timeout=120)


@pytest.mark.parametrize("argv, needle", [
    (["--density", "0.5"], "density must be a fraction in [0, 0.45] (paper measure) (got 0.5)"),
    (["--density", "lots"], "invalid density 'lots'"),
    (["--delay-sensor", "1000.5"], "relay.sensor.delay_ms must be within 0..1000 ms (got 1000.5)"),
    (["--delay-motor", "0.0001"], "relay.motor.delay_ms must be a whole number of microseconds"),
    (["--step", "0.15"], "step_ms must be a positive multiple of 0.1 ms up to 1000 ms (got 0.15)"),
    (["--duration", "-1"], "duration_s must be within 0..86400 s and positive (got -1.0)"),
    (["--loss", "2"], "relay.sensor.loss must be within 0..1 (got 2.0)"),
    (["--jitter-dist", "cauchy"], "invalid choice: 'cauchy'"),
    (["--fmi", "4"], "invalid choice: '4'"),
    (["--world", "moon"], "invalid choice: 'moon'"),
    (["--seed", "-3"], "error: seed must be an integer in 0..2^63-1 (got -3)"),
    (["--seed", str(2**63)], f"error: seed must be an integer in 0..2^63-1 (got {2**63})"),
    (["--param", "tau_fac"], "invalid --param 'tau_fac': expected NAME=NUMBER"),
    (["--fmi", "c", "--param", "no_such_knob=1"], "no_such_knob"),
    (["--obstacles", "10", "--density", "0.1"], "give --density or --obstacles, not both"),
    (["--gap-width", "3"], "--gap-width must go with --world gaps (got --gap-width 3.0 with --world clutter)"),
    (["--world", "gaps", "--gap-width", "0.2"], "gap_width_m must be in [0.5, 6.5] (got 0.2)"),
    (["--robot", "tank"], "invalid choice: 'tank'"),
    (["--transport", "memq", "--lcm-url", "udpm://239.255.76.67:7667"], "lcm_url must be unset unless transport"),
])
def test_bad_run_options_get_one_line_and_exit_2(tmp_path, capsys, argv, needle):
    # in-process (an exception other than the handled ones would fail the test); the shell path is tested below
    try:
        code = main(["run", "--out", str(tmp_path / "run"), *argv])
    except SystemExit as exit_:  # argparse's own refusals
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert needle in err
    assert not (tmp_path / "run").exists()  # bad input leaves no run folder
    assert not list(tmp_path.glob(".run.*"))


def test_bad_option_from_the_shell_has_no_traceback(tmp_path):
    for argv in (["--delay-sensor", "1000.5"], ["--jitter-dist", "cauchy"]):
        result = _cosim("run", "--out", str(tmp_path / "run"), *argv)
        assert result.returncode == 2 and "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_existing_out_folder_is_refused(tmp_path):
    (tmp_path / "taken").mkdir()
    result = _cosim("run", "--out", str(tmp_path / "taken"))
    assert result.returncode == 2 and "already exists" in result.stderr and "Traceback" not in result.stderr


def test_bad_replay_input_gets_one_line(tmp_path, capsys):
    junk = tmp_path / "junk.lcmlog"
    junk.write_bytes(b"not a log at all")
    for argv, needle in (([str(tmp_path / "missing.lcmlog")], "does not exist"),
                         ([str(junk)], "junk.lcmlog"),
                         ([str(junk), "--step", "0.15"], "junk.lcmlog")):
        assert main(["replay", *argv]) == 2
        err = capsys.readouterr().err
        assert needle in err and len(err.strip().splitlines()) == 1, err


def test_cosim_run_prints_the_finished_run_folder(tmp_path):
    result = _cosim("run", "--duration", "0.5", "--fmi", "c", "--quiet", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    folder = Path(tmp_path, result.stdout.strip().splitlines()[-1])
    assert folder.parent == tmp_path / "runs" and status(folder) == "finished"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["outcome"] == "timed_out" and summary["time_s"] == 0.5
    for name in ("config.json", "trajectory.csv", "motor.csv", "spikes.csv", "run.lcmlog", "trajectory.png",
                 "spike_raster.png", "event_heatmap.png"):
        assert (folder / name).stat().st_size > 0, name
    config = json.loads((folder / "config.json").read_text())["config"]
    assert config["world"]["density"] == 0.10 and config["relay"]["sensor"]["delay_ms"] == 0.0
    # the run's log fed back open-loop through the FMI 2.0 FMU gives the run's motor commands
    replayed = _cosim("replay", str(folder / "run.lcmlog"), "--fmi", "2", "--out", str(tmp_path / "replay.csv"))
    assert replayed.returncode == 0, replayed.stderr
    assert replayed.stdout.strip() == str(tmp_path / "replay.csv")
    run_rows = [line.split(",") for line in (folder / "motor.csv").read_text().splitlines()]
    replay_rows = [line.split(",") for line in (tmp_path / "replay.csv").read_text().splitlines()]
    assert len(replay_rows) == len(run_rows) == 102
    assert [r[:2] + r[3:] for r in replay_rows] == [r[:2] + r[3:] for r in run_rows]


def test_a_killed_run_never_looks_finished(tmp_path):
    out = tmp_path / "killed"
    child = subprocess.Popen(COSIM + ["run", "--duration", "60", "--fmi", "c", "--quiet", "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while not list(tmp_path.glob(".killed.*.partial/run.lcmlog")) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert not out.exists()
    partial = list(tmp_path.glob(".killed.*.partial"))
    assert len(partial) == 1 and status(partial[0]) == "incomplete"


def test_a_failing_run_is_marked_failed(tmp_path):
    with pytest.raises(RuntimeError):
        with RunFolder(tmp_path / "broken") as folder:
            folder.write_text("trajectory.csv", "t_us\n0\n")
            raise RuntimeError("brain node stopped answering")
    assert status(tmp_path / "broken") == "failed"
    assert (tmp_path / "broken" / "FAILED").read_text() == "RuntimeError: brain node stopped answering\n"
    assert not (tmp_path / "broken" / "summary.json").exists()


def test_bad_input_before_the_run_leaves_nothing_but_a_failure_during_it_is_kept(tmp_path):
    from cosim.errors import UserError

    with pytest.raises(UserError):
        with RunFolder(tmp_path / "never"):
            raise UserError("brain parameter 'x' is not a parameter")
    assert not (tmp_path / "never").exists() and not list(tmp_path.glob(".never.*"))
    with pytest.raises(UserError):
        with RunFolder(tmp_path / "midway") as folder:
            folder.write_text("run.lcmlog", "")
            raise UserError("forward_velocity must be a finite number (got nan)")
    assert status(tmp_path / "midway") == "failed"
