"""Everything a run records: the LCM log of all channels, trajectory, motor commands, spike counts, event maps.

The log is written in-process with lcm.EventLog from a subscription to every channel of the bus; its time
stamps are the simulated time [us] of the exchange in which the message travelled (message utimes carry the
exact times). The other records go to spool files in the run folder as the run goes (binary rows, a block at a
time), so the master's memory does not grow with the length of the run; the CSV files are written from them at
the end, floats printed with repr, so two equal runs give byte-identical files. The spools are the run folder's
scratch files (cosim.rundir.scratch_path): finishing or failing the folder removes them.
"""

from __future__ import annotations

import operator
from pathlib import Path
from typing import Iterable, Iterator

import lcm
import numpy as np

import gapfinder
from cosim.brains import Spikes
from cosim.lcm_bus import Bus
from cosim.rundir import scratch_path

TRAJECTORY_COLUMNS = ("t_us", "x", "y", "yaw", "forward_velocity", "yaw_rate", "collision", "obstacle_id",
                      "clearance_centre_m", "clearance_surface_m", "distance_from_start_m")
MOTOR_COLUMNS = ("seq", "computed_us", "applied_us", "forward_velocity", "yaw_rate", "turning", "winner",
                 "ofi_rate_hz")
LOG_FILE = "run.lcmlog"
_trajectory_row = operator.attrgetter(*TRAJECTORY_COLUMNS)
PIXEL_BATCH = 1 << 16  # events held (as their frames' arrays) before they are counted into the event map
SPOOL_ROWS = 1024  # rows held in memory before they go to their spool file (5 s of frames)
CSV_ROWS = 16384  # rows formatted at a time when a CSV file is written

# the Python types of the world's RobotState and of motor_command_t, as binary columns
_TRAJECTORY_DTYPE = np.dtype([(c, np.int64 if c in ("t_us", "obstacle_id") else bool if c == "collision"
                               else np.float64) for c in TRAJECTORY_COLUMNS])
# motor commands as computed, and when each one acted; `order` numbers both kinds of entry in arrival order
_COMPUTED_DTYPE = np.dtype([("order", np.int64), ("seq", np.int64), ("computed_us", np.int64),
                            ("forward_velocity", np.float64), ("yaw_rate", np.float64), ("turning", np.int64),
                            ("winner", np.int64), ("ofi_rate_hz", np.float64)])
_APPLIED_DTYPE = np.dtype([("order", np.int64), ("seq", np.int64), ("applied_us", np.int64)])
_SPIKE_DTYPE = np.dtype([("t_us", np.int64), ("population", np.int32), ("neuron", np.int32)])


def _cell(value: object) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)
    return "" if value is None else str(value)


def _csv_lines(rows: Iterable[tuple | list]) -> str:
    return "".join(",".join(_cell(v) for v in row) + "\n" for row in rows)


def csv_text(columns: tuple[str, ...] | list[str], rows: list[tuple]) -> str:
    return ",".join(columns) + "\n" + _csv_lines(rows)


class Spool:
    """Rows of one binary record type, appended as the run goes: held in memory up to SPOOL_ROWS rows, then
    appended to the spool file. A spool takes its rows one way: one tuple at a time (`append`) or as column
    arrays (`extend`). `rows()` maps the whole file as a structured array; more rows may follow."""

    def __init__(self, path: Path, dtype: np.dtype) -> None:
        self.path = path
        self.dtype = dtype
        self.written = 0
        self._rows: list[tuple] = []
        self._columns: list[tuple[np.ndarray, ...]] = []
        self._held = 0  # rows in _columns
        path.write_bytes(b"")

    @property
    def count(self) -> int:
        return self.written + len(self._rows) + self._held

    def append(self, row: tuple) -> None:
        rows = self._rows
        rows.append(row)
        if len(rows) >= SPOOL_ROWS:
            self.flush()

    def extend(self, *columns: np.ndarray) -> None:
        """Rows given as one array per field, in the order of the dtype's fields."""
        self._columns.append(columns)
        self._held += len(columns[0])
        if self._held >= SPOOL_ROWS:
            self.flush()

    def flush(self) -> None:
        if self._rows:
            block = np.array(self._rows, self.dtype)
            self._rows = []
        elif self._columns:
            block = np.empty(self._held, self.dtype)
            for name, parts in zip(self.dtype.names, zip(*self._columns)):
                block[name] = np.concatenate(parts)
            self._columns, self._held = [], 0
        else:
            return
        with open(self.path, "ab") as out:
            out.write(block.tobytes())
        self.written += len(block)

    def rows(self) -> np.ndarray:
        self.flush()
        if not self.written:
            return np.zeros(0, self.dtype)
        return np.memmap(self.path, self.dtype, mode="r", shape=(self.written,))


def _blocks(rows: np.ndarray) -> Iterator[list]:
    """The rows as Python values (ints, floats, bools), CSV_ROWS at a time."""
    for start in range(0, len(rows), CSV_ROWS):
        yield rows[start:start + CSV_ROWS].tolist()


class MotorRecord:
    """The motor commands of the run: what the brain computed and when each command acted on the robot. A command
    received again (same seq) replaces the earlier one, and only an application after it counts."""

    def __init__(self, folder: Path) -> None:
        self._computed = Spool(scratch_path(folder, "motor_computed"), _COMPUTED_DTYPE)
        self._applied = Spool(scratch_path(folder, "motor_applied"), _APPLIED_DTYPE)
        self._order = 0
        self._seqs: np.ndarray | None = None  # sorted seqs, built on the first question after a change

    def computed(self, msg: gapfinder.motor_command_t) -> None:
        self._computed.append((self._order, msg.seq, msg.utime, msg.forward_velocity, msg.yaw_rate, msg.turning,
                               msg.winner, msg.ofi_rate_hz))
        self._order += 1
        self._seqs = None

    def applied(self, seq: int, t_us: int) -> None:
        self._applied.append((self._order, seq, t_us))
        self._order += 1

    def _known(self) -> np.ndarray:
        if self._seqs is None:
            self._seqs = np.unique(self._computed.rows()["seq"])
        return self._seqs

    def __contains__(self, seq: int) -> bool:
        known = self._known()
        i = int(np.searchsorted(known, seq))
        return i < len(known) and int(known[i]) == seq

    def __len__(self) -> int:
        return len(self._known())

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """One entry per seq in seq order: its last computed command, and applied_us with -1 for none."""
        computed = self._computed.rows()
        # the last entry of each seq: sort by (seq, order), keep the entries followed by another seq
        computed = computed[np.lexsort((computed["order"], computed["seq"]))]
        last = np.append(computed["seq"][1:] != computed["seq"][:-1], True) if len(computed) else np.zeros(0, bool)
        computed = computed[last]
        applied = self._applied.rows()
        applied = applied[np.lexsort((applied["order"], applied["seq"]))]
        keep = np.append(applied["seq"][1:] != applied["seq"][:-1], True) if len(applied) else np.zeros(0, bool)
        applied = applied[keep]
        at = np.full(len(computed), -1, np.int64)
        i = np.searchsorted(computed["seq"], applied["seq"])
        ok = i < len(computed)
        ok[ok] = computed["seq"][i[ok]] == applied["seq"][ok]
        ok[ok] = applied["order"][ok] > computed["order"][i[ok]]  # applied after the command it belongs to
        at[i[ok]] = applied["applied_us"][ok]
        return computed, at

    def flush(self) -> None:
        self._computed.flush()
        self._applied.flush()


class Recorder:
    """Subscribes to the bus and records what the run folder holds; spool files go next to the log."""

    def __init__(self, bus: Bus, log_path: Path, populations: tuple[str, ...], width: int, height: int) -> None:
        folder = Path(log_path).parent
        self.clock_us = 0
        self.logged = 0
        self._log = lcm.EventLog(str(log_path), "w", overwrite=True)
        self._write_event = self._log.c_eventlog.write_event  # the C writer itself: one call less per message
        bus.subscribe_raw(self._on_raw)
        self.populations = populations
        self._trajectory = Spool(scratch_path(folder, "trajectory"), _TRAJECTORY_DTYPE)
        self.last_sample: tuple | None = None
        self.motor = MotorRecord(folder)
        self._spike_rows = Spool(scratch_path(folder, "spikes"), np.dtype(
            [("t_start_us", np.int64), ("t_end_us", np.int64)] + [(f"n{i}", np.int64) for i in range(len(populations))]))
        self._spike_record = Spool(scratch_path(folder, "spike_record"), _SPIKE_DTYPE)
        self.has_spike_record = False  # the brain reported spike lists (the C core, the FMI 3.0 FMU)
        self._width, self._height = width, height
        self._pixel_counts = np.zeros(width * height, np.int64)
        # the columns and rows of the frames' events not yet in _pixel_counts (the frames' own arrays)
        self._columns: list[np.ndarray] = []
        self._rows: list[np.ndarray] = []
        self._queued = 0
        self.packets = 0
        self.events = 0
        self.dropped = 0

    def _on_raw(self, channel: str, data: bytes) -> None:
        self._write_event(self.clock_us, channel, data)
        self.logged += 1

    def frame(self, frame: object) -> None:
        """A camera frame as the world produced it (the EVENTS packet carries the same)."""
        self.packets += 1
        n = frame.count
        self.events += n
        self.dropped += frame.dropped
        if n:
            self._columns.append(frame.x)
            self._rows.append(frame.y)
            self._queued += n
            if self._queued >= PIXEL_BATCH:
                self._count_pixels()

    def _count_pixels(self) -> None:
        """Add the queued events to the event map (one bincount for many frames)."""
        if not self._queued:
            return
        pixels = np.concatenate(self._rows).astype(np.int64)
        pixels *= self._width
        pixels += np.concatenate(self._columns)
        self._pixel_counts += np.bincount(pixels, minlength=self._pixel_counts.size)
        self._columns, self._rows, self._queued = [], [], 0

    @property
    def event_map(self) -> np.ndarray:
        """Events per pixel, rows top to bottom."""
        self._count_pixels()
        return self._pixel_counts.reshape(self._height, self._width)

    def sample(self, state: object) -> None:
        self.last_sample = row = _trajectory_row(state)
        self._trajectory.append(row)

    def motor_computed(self, msg: gapfinder.motor_command_t) -> None:
        self.motor.computed(msg)

    def motor_applied(self, seq: int, t_us: int) -> None:
        self.motor.applied(seq, t_us)

    def activity(self, t0: int, t1: int, counts: np.ndarray, spikes: Spikes | None) -> None:
        self._spike_rows.append((t0, t1, *counts.tolist()))
        if spikes is not None:
            self.has_spike_record = True
            if len(spikes.t_us):
                self._spike_record.extend(spikes.t_us, spikes.population, spikes.neuron)

    def close(self) -> None:
        """Close the log and write out what the spools hold (they stay readable, and take rows still)."""
        self._log.close()
        for spool in (self._trajectory, self._spike_rows, self._spike_record, self.motor):
            spool.flush()

    # -- results --------------------------------------------------------------------------------------------
    def trajectory_array(self, column: str) -> np.ndarray:
        return np.array(self._trajectory.rows()[column], dtype=np.float64)

    def spike_steps(self) -> tuple[np.ndarray, np.ndarray]:
        """End time of every communication step and its spike counts per population (steps x populations)."""
        rows = self._spike_rows.rows()
        counts = np.empty((len(rows), len(self.populations)), np.int64)
        for i in range(len(self.populations)):
            counts[:, i] = rows[f"n{i}"]
        return np.array(rows["t_end_us"]), counts

    def spike_totals(self) -> dict[str, int]:
        rows = self._spike_rows.rows()
        return {p: int(rows[f"n{i}"].sum()) if len(rows) else 0 for i, p in enumerate(self.populations)}

    def spike_record(self) -> Spikes | None:
        """The recorded spikes of the run (arrays mapped from the spool), or None if the brain reported none."""
        if not self.has_spike_record:
            return None
        rows = self._spike_record.rows()
        return Spikes(rows["t_us"], rows["population"], rows["neuron"])

    def trajectory_csv(self) -> Iterator[str]:
        yield ",".join(TRAJECTORY_COLUMNS) + "\n"
        for block in _blocks(self._trajectory.rows()):
            yield _csv_lines(block)

    def motor_csv(self) -> Iterator[str]:
        yield ",".join(MOTOR_COLUMNS) + "\n"
        computed, applied = self.motor.table()
        for start in range(0, len(computed), CSV_ROWS):
            part = computed[start:start + CSV_ROWS]
            at = applied[start:start + CSV_ROWS].tolist()
            columns = [part[c].tolist() for c in ("seq", "computed_us", "forward_velocity", "yaw_rate", "turning",
                                                  "winner", "ofi_rate_hz")]
            yield _csv_lines((s, c, None if a < 0 else a, v, w, turn, win, ofi)
                             for s, c, a, v, w, turn, win, ofi in zip(columns[0], columns[1], at, *columns[2:]))

    def spikes_csv(self) -> Iterator[str]:
        yield ",".join(("t_start_us", "t_end_us", *self.populations)) + "\n"
        for block in _blocks(self._spike_rows.rows()):
            yield _csv_lines(block)
