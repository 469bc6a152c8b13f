"""The recorder writes its record to spool files as the run goes: the CSV files come out as they did from rows
held in memory, motor commands keep one row per seq (the last one received, applied only after it), the memory
of the recording does not grow with the run, and a finished or failed run folder holds no spool."""

from __future__ import annotations

import math
import tracemalloc
from types import SimpleNamespace

import numpy as np
import pytest

from cosim import recorder as rec_module
from cosim.brains import Spikes
from cosim.lcm_bus import Bus
from cosim.recorder import MOTOR_COLUMNS, TRAJECTORY_COLUMNS, Recorder, Spool, csv_text
from cosim.rundir import SCRATCH_SUFFIX, RunFolder, status

POPULATIONS = ("SPTC", "TDE_LR", "WTA")


@pytest.fixture
def recorder(tmp_path):
    bus = Bus("memq://")
    rec = Recorder(bus, tmp_path / "run.lcmlog", POPULATIONS, 128, 40)
    yield rec
    rec.close()
    bus.close()


def _state(rng: np.random.Generator, t_us: int) -> SimpleNamespace:
    special = [math.nan, math.inf, -0.0, 1e-300, 5e16]
    value = lambda: float(rng.choice(special)) if rng.random() < 0.1 else float(rng.normal())  # noqa: E731
    hit = int(rng.integers(-1, 20))
    return SimpleNamespace(t_us=t_us, x=value(), y=value(), yaw=value(), forward_velocity=value(), yaw_rate=value(),
                           collision=hit >= 0, obstacle_id=hit, clearance_centre_m=value(),
                           clearance_surface_m=value(), distance_from_start_m=value())


def _command(seq: int, utime: int, rng: np.random.Generator) -> SimpleNamespace:
    return SimpleNamespace(seq=seq, utime=utime, forward_velocity=float(rng.normal()), yaw_rate=float(rng.normal()),
                           turning=int(rng.integers(-1, 2)), winner=int(rng.integers(-1, 60)),
                           ofi_rate_hz=float(rng.uniform(0, 300)))


def _joined(pieces) -> str:
    return "".join(pieces)


def test_csv_files_are_the_rows_as_held_in_memory(recorder, monkeypatch):
    monkeypatch.setattr(rec_module, "SPOOL_ROWS", 7)  # many blocks
    monkeypatch.setattr(rec_module, "CSV_ROWS", 5)
    rng = np.random.default_rng(0)
    states = [_state(rng, 5000 * k) for k in range(40)]
    counts = [rng.integers(0, 2**40, len(POPULATIONS)) for _ in range(23)]
    for k, state in enumerate(states):
        recorder.sample(state)
        if k < len(counts):
            recorder.activity(5000 * k, 5000 * (k + 1), counts[k], None)
    rows = [tuple(getattr(s, c) for c in TRAJECTORY_COLUMNS) for s in states]
    assert _joined(recorder.trajectory_csv()) == csv_text(TRAJECTORY_COLUMNS, rows)
    spike_rows = [(5000 * k, 5000 * (k + 1), *c.tolist()) for k, c in enumerate(counts)]
    assert _joined(recorder.spikes_csv()) == csv_text(("t_start_us", "t_end_us", *POPULATIONS), spike_rows)
    assert recorder.spike_totals() == {p: int(sum(c[i] for c in counts)) for i, p in enumerate(POPULATIONS)}
    t_end, table = recorder.spike_steps()
    assert t_end.tolist() == [r[1] for r in spike_rows] and table.tolist() == [list(r[2:]) for r in spike_rows]
    assert recorder.last_sample == rows[-1]
    assert recorder.trajectory_array("x").tobytes() == np.array([r[1] for r in rows]).tobytes()
    assert recorder.spike_record() is None  # no brain spike list was reported


def test_motor_rows_follow_a_dict_of_one_row_per_seq(recorder, monkeypatch):
    """As the in-memory record did: a command received again replaces the row, an application sets applied_us of
    the row there is; rows come out in seq order. Duplicates and reordering are what a faulty bus delivers."""
    monkeypatch.setattr(rec_module, "SPOOL_ROWS", 16)
    rng = np.random.default_rng(3)
    reference: dict[int, list] = {}
    for _ in range(600):
        seq = int(rng.integers(0, 120))
        if rng.random() < 0.6:
            msg = _command(seq, 5000 * seq, rng)
            recorder.motor_computed(msg)
            reference[seq] = [seq, msg.utime, None, msg.forward_velocity, msg.yaw_rate, msg.turning, msg.winner,
                              msg.ofi_rate_hz]
        elif seq in recorder.motor:
            assert seq in reference
            t = int(rng.integers(0, 10**7))
            recorder.motor_applied(seq, t)
            reference[seq][2] = t
        else:
            assert seq not in reference
    assert len(recorder.motor) == len(reference)
    expected = csv_text(MOTOR_COLUMNS, [tuple(reference[k]) for k in sorted(reference)])
    assert _joined(recorder.motor_csv()) == expected
    assert any(row[2] is None for row in reference.values()) and any(row[2] for row in reference.values())


def test_spool_keeps_the_order_of_rows_across_blocks(tmp_path, monkeypatch):
    monkeypatch.setattr(rec_module, "SPOOL_ROWS", 10)
    dtype = np.dtype([("a", np.int64), ("b", np.float64)])
    rows, columns = Spool(tmp_path / ".rows.spool", dtype), Spool(tmp_path / ".columns.spool", dtype)
    expected_rows, expected_columns = [], []
    for k in range(30):
        rows.append((k, k / 7))
        expected_rows.append((k, k / 7))
        block = [(100 * k + i, i / 3) for i in range(k % 7)]
        columns.extend(np.array([a for a, _ in block], np.int64), np.array([b for _, b in block]))
        expected_columns.extend(block)
        if k == 17:  # readable while rows keep coming
            assert rows.rows().tolist() == expected_rows and columns.rows().tolist() == expected_columns
    assert rows.rows().tolist() == expected_rows and rows.count == 30
    assert columns.rows().tolist() == expected_columns and columns.count == len(expected_columns)


def test_recording_memory_does_not_grow_with_the_run(recorder):
    """80 s of steps at 200 Hz with a spike list each step: the Python heap after 80 s is what it was after 20 s
    (the record held in memory grew by ~4 kB per step: 48 MB here)."""
    rng = np.random.default_rng(5)
    state = _state(rng, 0)
    spikes = Spikes(np.arange(20, dtype=np.int64), np.zeros(20, np.int32), np.arange(20, dtype=np.int32))
    counts = np.arange(len(POPULATIONS), dtype=np.int64)

    def steps(first: int, n: int) -> None:
        for k in range(first, first + n):
            recorder.sample(state)
            recorder.motor_computed(_command(k, 5000 * k, rng))
            recorder.motor_applied(k, 5000 * k)
            recorder.activity(5000 * k, 5000 * (k + 1), counts, spikes)

    tracemalloc.start()
    try:
        steps(0, 4_000)
        after_20_s = tracemalloc.get_traced_memory()[0]
        steps(4_000, 12_000)
        after_80_s = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    assert after_80_s - after_20_s < 1_000_000  # at most a block of rows per spool, not 12 000 steps x 4 kB
    assert len(recorder.motor) == 16_000
    assert len(recorder.spike_record().t_us) == 16_000 * 20


@pytest.mark.parametrize("ending", ["finish", "fail"])
def test_a_run_folder_in_place_holds_no_spool(tmp_path, ending):
    folder = RunFolder(tmp_path / "run")
    bus = Bus("memq://")
    rec = Recorder(bus, folder.file("run.lcmlog"), POPULATIONS, 128, 40)
    rec.sample(_state(np.random.default_rng(0), 0))
    rec.close()
    bus.close()
    assert len(list(folder.path.glob(f".*{SCRATCH_SUFFIX}"))) == 5
    folder.write_text("trajectory.csv", rec.trajectory_csv())
    folder.finish({"status": "finished"}) if ending == "finish" else folder.fail("the brain node died")
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == sorted(
        ["run.lcmlog", "trajectory.csv", "summary.json" if ending == "finish" else "FAILED"])
    assert status(tmp_path / "run") == ("finished" if ending == "finish" else "failed")
