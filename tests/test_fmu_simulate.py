"""Simulating the FMUs with FMPy gives, bit for bit, what driving the SNN core directly gives (gf_fmu_replay, the
C API without FMI); the rule for steps that are not a multiple of 0.1 ms; parameters and their refusals."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv

from cosim import fmu_paths, snn
from cosim.fmu_drive import FmuRunner, run_input_file


@pytest.fixture(scope="module")
def direct(build_dir, tmp_path_factory):
    """The reference recording driven straight into the core, outputs per 5 ms communication point."""
    out = tmp_path_factory.mktemp("direct") / "direct.csv"
    subprocess.run([str(fmu_paths.tool("gf_fmu_replay")), "run", str(fmu_paths.reference_file("events.csv")), str(out)],
                   check=True)
    table = read_csv(str(out))
    assert len(table) == 401
    # the run is not trivial: the network turns both ways and the OFI estimate moves
    assert set(table["turning"]) == {-1, 0, 1} and table["ofi_rate"].max() > 50 and table["spikes.TDE_LR"].sum() > 0
    return table


def _resource(kind: str, name: str, folder) -> str:
    target = folder / f"{kind}_{name}"
    target.write_bytes(zipfile.ZipFile(fmu_paths.fmu_path(kind)).read(f"resources/{name}"))
    return str(target)


def _assert_identical(table, rows_or_table, names):
    for name in names:
        got = [r[name] for r in rows_or_table] if isinstance(rows_or_table, list) else list(rows_or_table[name])
        assert got == list(table[name]), name  # exact equality of every double: bit for bit


def test_fmpy_simulate_command_line_fmi2_is_bit_identical_to_the_core(direct, tmp_path):
    inputs = _resource("fmi2", "GapFinderSNN_in.csv", tmp_path)
    out = tmp_path / "out.csv"
    result = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(fmu_paths.fmu_path("fmi2")),
                             "--input-file", inputs, "--output-interval", "0.005", "--output-file", str(out)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    simulated = read_csv(str(out))
    assert len(simulated) == len(direct)
    np.testing.assert_allclose(simulated["time"], direct["time"], rtol=0, atol=1e-12)
    _assert_identical(direct, simulated, [n for n in direct.dtype.names if n != "time"])


def test_fmi3_through_fmpy_is_bit_identical_to_the_core(direct, tmp_path):
    rows = run_input_file(fmu_paths.fmu_path("fmi3"), _resource("fmi3", "GapFinderSNN_in.csv", tmp_path))
    assert len(rows) == len(direct)
    _assert_identical(direct, rows, [n for n in direct.dtype.names if n != "time"])


def test_reference_output_in_the_fmu_is_the_direct_run(direct, tmp_path):
    for kind in ("fmi3", "fmi2"):
        ref = read_csv(_resource(kind, "GapFinderSNN_ref.csv", tmp_path))
        _assert_identical(direct, ref, direct.dtype.names)


def test_fmpy_simulate_command_line_fmi3_without_events(tmp_path, build_dir):
    """fmpy simulate runs the FMI 3.0 FMU from the command line (its CSV input cannot carry arrays, see docs)."""
    out = tmp_path / "out3.csv"
    subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(fmu_paths.fmu_path("fmi3")), "--stop-time",
                    "0.2", "--output-interval", "0.005", "--output-file", str(out)], check=True, timeout=300)
    events = tmp_path / "none.csv"
    events.write_text("t_us,x,y,polarity\n")
    ref = tmp_path / "ref.csv"
    subprocess.run([str(fmu_paths.tool("gf_fmu_replay")), "run", str(events), str(ref), "--stop-us", "200000"],
                   check=True)
    direct = read_csv(str(ref))
    _assert_identical(direct, read_csv(str(out)), [n for n in direct.dtype.names if n != "time"])
    assert direct["spikes.WTA"].sum() > 0  # the Poisson drive alone makes the WTA fire


def _recording(stop_us: int):
    ev = np.loadtxt(fmu_paths.reference_file("events.csv"), delimiter=",", skiprows=1, dtype=np.int64, ndmin=2)
    ev = ev[ev[:, 0] < stop_us].copy()
    ev[:, 0] += (np.arange(len(ev)) * 37) % 100  # times off the 0.1 ms grid
    return ev[np.argsort(ev[:, 0], kind="stable")]


def _drive(kind: str, ev, step_points_us):
    runner = FmuRunner(fmu_paths.fmu_path(kind))
    try:
        rows = []
        for t0, t1 in zip(step_points_us[:-1], step_points_us[1:]):
            piece = ev[(ev[:, 0] >= t0) & (ev[:, 0] < t1)]
            runner.step(t0 * 1e-6, (t1 - t0) * 1e-6, piece[:, 1], piece[:, 2], piece[:, 3], piece[:, 0] - t0)
            rows.append((t1, runner.outputs()))
        return rows
    finally:
        runner.close()


@pytest.mark.parametrize("kind, stop", [("fmi3", 900_000), ("fmi2", 150_000)])
def test_steps_off_the_grid_advance_the_core_to_floor_and_carry_the_remainder(kind, stop, build_dir):
    """Rule: the core advances to floor(t / 0.1 ms); the remainder carries into the next step; an event at t_e
    enters at step ceil(t_e / 0.1 ms). So at any communication point t the outputs equal those of a 0.1 ms
    stepping at floor(t / 0.1 ms), and spike totals over a run do not depend on the step sizes."""
    ev = _recording(stop)  # 0.9 s reaches the optic-flow phase after the first saccade
    fine = dict(_drive(kind, ev, list(range(0, stop + 1, 100))))
    rng = np.random.default_rng(3)
    points = np.unique(np.concatenate([[0, stop], rng.integers(1, stop, stop // 600)]))
    coarse = _drive(kind, ev, [int(p) for p in points])
    assert any(t % 100 for t, _ in coarse)
    for t, out in coarse:
        ref = fine.get(t // 100 * 100) if t >= 100 else None
        if ref is None:
            continue
        assert [out[n] for n in ("forward_velocity", "yaw_rate", "ofi_rate", "turning")] == \
               [ref[n] for n in ("forward_velocity", "yaw_rate", "ofi_rate", "turning")], t
    names = [n for n in coarse[0][1] if n.startswith("spikes.")]
    total_fine = {n: sum(o[n] for o in fine.values()) for n in names}
    total_coarse = {n: sum(o[n] for _, o in coarse) for n in names}
    assert total_coarse == total_fine and sum(total_fine.values()) > 0
    if stop >= 900_000:
        assert total_fine["spikes.SPTC"] > 0 and total_fine["spikes.TDE_LR"] > 0
        assert len({out["ofi_rate"] for _, out in coarse}) > 100


def test_events_count_is_reset_by_each_step(build_dir):
    runner = FmuRunner(fmu_paths.fmu_path("fmi3"))
    try:
        vr = runner.variables["events.count"].valueReference
        runner.step(0.0, 0.005, [10, 11, 12], [5, 5, 5], [1, 1, 1], [100, 200, 300])
        assert runner.fmu.getInt32([vr]) == [0]
        runner.fmu.setInt32([vr], [2])
        assert runner.fmu.getInt32([vr]) == [2]
    finally:
        runner.close()


def test_unset_parameters_take_the_defaults_of_the_chosen_profile(build_dir):
    import ctypes

    cfg = snn._Config()
    assert snn.lib().gf_config_init(ctypes.byref(cfg), 0, 1) == 0
    names = [p.name for p in snn.parameters()]
    for kind in ("fmi3", "fmi2"):
        runner = FmuRunner(fmu_paths.fmu_path(kind), {"profile": 1})
        try:
            got = runner.fmu.getReal if kind == "fmi2" else runner.fmu.getFloat64
            i = names.index("w_sptc_tde_neighbour")
            assert got([runner.variables[names[i]].valueReference]) == [cfg.value[i]] == [20.0]
        finally:
            runner.close()


@pytest.mark.parametrize("kind", ["fmi3", "fmi2"])
def test_out_of_range_parameter_is_refused_with_a_log_line(kind, build_dir):
    log: list[str] = []
    with pytest.raises(Exception):
        FmuRunner(fmu_paths.fmu_path(kind), {"network": 2}, log=log)
    assert any("logStatusError: network = 2 is out of range [0, 1]" in line for line in log), log
    log.clear()
    with pytest.raises(Exception):
        FmuRunner(fmu_paths.fmu_path(kind), {"poisson_rate": -5.0}, log=log)
    assert any("poisson_rate = -5 is out of range" in line for line in log), log


LOGGED_THEN_UNLOGGED = """
import gc
from cosim import fmu_paths
from cosim.fmu_drive import FmuRunner
log = []
first = FmuRunner(fmu_paths.fmu_path("fmi2"), log=log)
first.close()
del first, log
gc.collect()
second = FmuRunner(fmu_paths.fmu_path("fmi2"))
try:
    second.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=0.005)
except Exception as err:
    print("refused:", err)
second.close()
"""


def test_an_fmi2_message_after_a_logged_runner_has_gone_reaches_fmpys_printer(build_dir):
    """FMPy's native FMI 2.0 logger proxy holds one logger per process; a runner's own logger must not outlive
    its registration there (it crashed the next message of any FMI 2.0 instance)."""
    done = subprocess.run([sys.executable, "-c", LOGGED_THEN_UNLOGGED], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "currentCommunicationPoint = 5 s differs from the FMU time" in done.stdout
    assert "refused: fmi2DoStep failed with status 3" in done.stdout
