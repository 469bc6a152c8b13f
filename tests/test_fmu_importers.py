"""Importers independent of FMPy get, bit for bit, what the SNN core gives when driven directly: libcosim (DNV's
co-simulation library, FMI 2.0 through the FMI Library) and ecos (a co-simulation engine on fmi4c, FMI 2.0 and 3.0).
Neither sets FMI 3.0 arrays, so the FMI 3.0 FMU runs there without events (the Poisson-driven WTA and motor chain)."""

from __future__ import annotations

import subprocess

import numpy as np
from fmpy.util import read_csv

from cosim import fmu_paths

STEP_US = 5000
STOP_US = 1_000_000
FIELDS = ("events.x", "events.y", "events.polarity", "events.t_us")
REAL_OUTPUTS = ["forward_velocity", "yaw_rate", "ofi_rate"]


def _recording(tmp_path, rows: int | None = 4):
    """The top `rows` rows of the reference recording (whole macropixels, so SPTC and TDE still respond; these
    importers take a call per scalar, so the full load would take minutes), or no events (rows None), and the
    outputs of the SNN core driven directly with it."""
    events = np.loadtxt(fmu_paths.reference_file("events.csv"), delimiter=",", skiprows=1, dtype=np.int64)
    events = events[(events[:, 2] < (rows or 0)) & (events[:, 0] < STOP_US)]
    recording = tmp_path / "events.csv"
    np.savetxt(recording, events, fmt="%d", delimiter=",", header="t_us,x,y,polarity", comments="")
    direct_csv = tmp_path / "direct.csv"
    subprocess.run([str(fmu_paths.tool("gf_fmu_replay")), "run", str(recording), str(direct_csv), "--stop-us",
                    str(STOP_US)], check=True)
    return events, read_csv(str(direct_csv))


def _int_outputs(direct) -> list[str]:
    return ["turning", "winner"] + [n for n in direct.dtype.names if n.startswith("spikes.")]


def _steps(events):
    """Per communication step: its start (us) and its events with times relative to it."""
    for t0 in range(0, STOP_US, STEP_US):
        step = events[(events[:, 0] >= t0) & (events[:, 0] < t0 + STEP_US)]
        yield t0, np.column_stack([step[:, 1], step[:, 2], step[:, 3], step[:, 0] - t0])


def _assert_rows_are_direct(rows, direct, int_names: list[str]):
    assert len(rows) == len(direct) - 1
    for name in REAL_OUTPUTS + int_names:
        assert [r[name] for r in rows] == list(direct[name][1:]), name


def test_libcosim_runs_the_fmi2_fmu_bit_identically(build_dir, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    events, direct = _recording(tmp_path)
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=STEP_US * 1000)  # nanoseconds
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu_paths.fmu_path("fmi2")),
                                                                  instance_name="snn"))
    override = CosimManipulator.create_override()
    execution.add_manipulator(override)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    int_names = _int_outputs(direct)
    rows = []
    for _, step in _steps(events):
        n = len(step)
        refs = [vr["events.count"]] + [vr[f"{f}[{k + 1}]"] for f in FIELDS for k in range(n)]
        override.slave_integer_values(index, refs, [n] + step.T.ravel().tolist())
        assert execution.step()
        reals = observer.last_real_values(index, [vr[name] for name in REAL_OUTPUTS])
        ints = observer.last_integer_values(index, [vr[name] for name in int_names])
        rows.append(dict(zip(REAL_OUTPUTS + int_names, reals + ints)))
    _assert_rows_are_direct(rows, direct, int_names)
    assert direct["spikes.TDE_LR"].sum() > 0 and direct["spikes.SPTC"].sum() > 0


def _run_in_ecos(kind: str, events, int_names: list[str]) -> list[dict]:
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("snn", str(fmu_paths.fmu_path(kind)))
    rows = []
    with EcosSimulation(structure=structure, step_size=STEP_US * 1e-6) as sim:
        sim.init()
        for _, step in _steps(events):
            sim.set_integer("snn::events.count", len(step))
            for f, column in zip(FIELDS, step.T):
                for k, value in enumerate(column.tolist()):
                    sim.set_integer(f"snn::{f}[{k + 1}]", value)
            sim.step()
            row = {name: sim.get_real(f"snn::{name}") for name in REAL_OUTPUTS}
            row.update({name: sim.get_integer(f"snn::{name}") for name in int_names})
            rows.append(row)
        sim.terminate()
    return rows


def test_ecos_runs_the_fmi2_fmu_with_events_bit_identically(build_dir, tmp_path):
    events, direct = _recording(tmp_path)
    int_names = _int_outputs(direct)
    _assert_rows_are_direct(_run_in_ecos("fmi2", events, int_names), direct, int_names)
    assert direct["spikes.TDE_LR"].sum() > 0 and direct["spikes.SPTC"].sum() > 0


def test_ecos_runs_the_fmi3_fmu_without_events_bit_identically(build_dir, tmp_path):
    """ecos 0.7.2 reads FMI 3.0 UInt32 variables through its Int32 cache (a read of spikes.WTA changes what it then
    returns for winner), so the FMI 3.0 spike counts are compared through FMPy elsewhere; here the Float64 and
    Int32 outputs."""
    events, direct = _recording(tmp_path, rows=None)
    assert len(events) == 0
    int_names = ["turning", "winner"]
    _assert_rows_are_direct(_run_in_ecos("fmi3", events, int_names), direct, int_names)
    assert set(direct["turning"]) >= {-1, 0} and direct["spikes.WTA"].sum() > 0
