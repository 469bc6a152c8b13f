"""Sweeps of many runs on dask.distributed, one run folder per run, resumable.

A sweep is a list of jobs, each with a unique run id, the factors that describe it (the columns of the table) and
the configuration its task takes. Every job runs in a Dask worker into `<out>/runs/<run_id>` through a RunFolder,
so the folder only ever appears complete (summary.json) or failed (FAILED); a closed-loop job calls the master's
`run` exactly as `cosim run` does. The driver rewrites `<out>/table.csv` (plan order, no wall-clock columns, so the
same plan gives the same bytes) and `<out>/timing.csv` atomically after every finished run.

Resume: a sweep started again on the same folder skips every finished run, re-runs runs that were interrupted
(their hidden partial folders are removed, FAILED "interrupted" folders replaced) and keeps recorded failures
unless asked to retry them. A run that raises, or whose worker dies twice, is recorded as failed with its error and
the sweep goes on. Results depend only on each run's own seed, never on which worker ran it.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import logging
import os
import shutil
import sys
import time
import traceback
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

from cosim.errors import UserError
from cosim.rundir import FAILED, SUMMARY, RunFolder, check_path, status, to_json, write_atomic

RUNS_DIR = "runs"
PLAN_FILE = "sweep.json"
MAX_WORKERS_PER_CORE = 4
TABLE_FILE = "table.csv"
TIMING_FILE = "timing.csv"
LOCK_FILE = ".sweep.lock"
# Summary fields that measure the machine, not the run: kept out of the table so it is reproducible.
TIMING_FIELDS = ("wall_s", "real_time_factor", "master_pct", "files_s", "cpu_s", "cpu_pct")
INTERRUPTED = "interrupted"
WORKER_CRASH_RETRIES = 1   # a run whose worker dies is tried once more on another worker, then recorded as failed


@dataclass(frozen=True)
class LoopRun:
    """The configuration of a closed-loop job: the run, and whether its LCM log is kept. The log holds every event
    packet (about 3 MB per simulated second in clutter), so sweeps drop it by default; every other file of the
    folder is what `cosim run` writes."""

    run: Any              # cosim.config.RunConfig
    keep_log: bool = False


def closed_loop(job: LoopRun, folder: RunFolder) -> dict:
    """The task of a closed-loop job: one run of the master into the folder, as `cosim run` does it."""
    from cosim import master
    from cosim.recorder import LOG_FILE

    summary = master.run(job.run, folder).summary
    if not job.keep_log:
        folder.file(LOG_FILE).unlink(missing_ok=True)
    return summary


@dataclass(frozen=True)
class Job:
    """One run of a sweep.

    run_id: folder name under <out>/runs, unique within the sweep (letters, digits, '-', '_', '.').
    params: the factors of this run, JSON scalars; they become the first columns of the table.
    config: the picklable argument of `task` (a LoopRun for closed-loop runs).
    task: a module-level function (config, RunFolder) -> summary dict, executed in a worker.
    """

    run_id: str
    params: dict[str, Any]
    config: Any
    task: Callable[[Any, RunFolder], dict] = closed_loop

    def __post_init__(self) -> None:
        ok = self.run_id and not self.run_id.startswith(".") and all(c.isalnum() or c in "-_." for c in self.run_id)
        if not ok:
            raise UserError(f"run_id must be letters, digits, '-', '_' or '.' and not start with '.' "
                            f"(got {self.run_id!r})")


@dataclass
class Record:
    """What the sweep knows about one run."""

    run_id: str
    params: dict[str, Any]
    status: str                       # finished | failed | pending
    summary: dict[str, Any] = field(default_factory=dict)
    error: str = ""


# ---------------------------------------------------------------------------------------------------------------
# worker side


def execute(job: Job, runs_dir: str) -> dict:
    """Run one job into its folder (in a worker) unless the folder exists; never raises.

    The folder is the truth: the returned {'status', 'summary' | 'error'} is read back from it, so a job that Dask
    runs again (its first worker died after finishing it) reports the first result and changes nothing."""
    final = Path(runs_dir) / job.run_id
    try:
        if not final.exists():
            folder = RunFolder(final)
            with folder:
                try:
                    summary = job.task(job.config, folder)
                except Exception:
                    folder.write_text("traceback.txt", traceback.format_exc())
                    raise
                folder.finish(summary)
    except Exception as err:  # the folder is FAILED already, except after a UserError, which removes it
        if not final.exists():
            RunFolder(final).fail(f"{type(err).__name__}: {err}")
    return folder_result(final)


def folder_result(path: Path) -> dict:
    if status(path) == "finished":
        return {"status": "finished", "summary": read_summary(path)}
    return {"status": "failed", "error": read_failure(path)}


def _json_object(path: Path, what: str, remedy: str) -> dict:
    """The JSON object of a file of the sweep folder; a damaged one is named, with what to do about it."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as err:  # ValueError: not JSON, or bytes that are not UTF-8
        data, reason = None, str(err)
    else:
        reason = f"got {type(data).__name__}"
    if not isinstance(data, dict):
        raise UserError(f"{path} must be the JSON object of {what} ({reason}); {remedy}")
    return data


def read_summary(path: Path) -> dict:
    return _json_object(path / SUMMARY, "a finished run", "remove the run folder to run it again")


# ---------------------------------------------------------------------------------------------------------------
# the folder of a sweep


def read_failure(path: Path) -> str:
    if not (path / FAILED).exists():
        return "no summary.json and no FAILED"
    return (path / FAILED).read_text(errors="replace").strip()


def _remove_partials(runs: Path, run_id: str | None = None) -> None:
    """Hidden partial folders of runs that never finished (a killed process leaves them)."""
    prefix = f".{run_id}." if run_id else "."
    for partial in runs.glob(f"{prefix}*.partial"):
        shutil.rmtree(partial, ignore_errors=True)


def _check_plan(out: Path, jobs: list[Job]) -> None:
    """The folder may hold an earlier (smaller or equal) plan; a run id may not change its factors."""
    ids = [j.run_id for j in jobs]
    if len(set(ids)) != len(ids):
        dup = sorted({i for i in ids if ids.count(i) > 1})
        raise UserError(f"run ids must be unique in a sweep (repeated: {', '.join(dup[:5])})")
    plan_path = out / PLAN_FILE
    plan = {j.run_id: j.params for j in jobs}
    if plan_path.exists():
        earlier = _json_object(plan_path, "the sweep's plan", "remove it to start over").get("runs")
        if not isinstance(earlier, dict):
            raise UserError(f"{plan_path} must hold the sweep's runs as an object (got {str(earlier)[:80]!r}); "
                            f"remove it to start over")
        for run_id, params in earlier.items():
            if run_id in plan and plan[run_id] != params:
                raise UserError(f"--out {out} holds a different sweep: run {run_id} had factors {params}, "
                                f"now {plan[run_id]}; choose a new folder")
        plan = {**earlier, **plan}
    write_atomic(plan_path, to_json({"runs": plan}))


def _lock(out: Path) -> io.TextIOWrapper:
    handle = open(out / LOCK_FILE, "a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        raise UserError(f"--out {out} is in use by another sweep (lock {out / LOCK_FILE})") from None
    return handle


def scan(jobs: list[Job], runs: Path, retry_failed: bool = False) -> list[Record]:
    """The state of every job from its folder; folders to be run again are removed."""
    records = []
    for job in jobs:
        path = runs / job.run_id
        state = status(path) if path.exists() else "pending"
        if state == "finished":
            records.append(Record(job.run_id, job.params, "finished", read_summary(path)))
            continue
        if state == "failed":
            reason = read_failure(path)
            if reason != INTERRUPTED and not retry_failed:
                records.append(Record(job.run_id, job.params, "failed", error=reason))
                continue
        if path.exists():  # interrupted, retried, or a folder without either mark
            shutil.rmtree(path)
        records.append(Record(job.run_id, job.params, "pending"))
    return records


# ---------------------------------------------------------------------------------------------------------------
# table


def _flatten(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(value)
        else:
            out[name] = value
    return out


def rows(records: Iterable[Record]) -> list[dict[str, Any]]:
    """One flat row per run: run_id, status, error, the factors, then the summary fields (timing excluded)."""
    out = []
    for r in records:
        row: dict[str, Any] = {"run_id": r.run_id, "status": r.status, "error": r.error}
        row.update(r.params)
        flat = _flatten({k: v for k, v in r.summary.items() if k not in TIMING_FIELDS})
        row.update({k: v for k, v in flat.items() if k not in row})
        out.append(row)
    return out


def _csv(table: list[dict[str, Any]]) -> str:
    columns: list[str] = []
    for row in table:
        columns.extend(k for k in row if k not in columns)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in table:
        writer.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()


def write_tables(out: Path, records: list[Record]) -> None:
    write_atomic(out / TABLE_FILE, _csv(rows(records)))
    timing = [{"run_id": r.run_id, **_flatten({k: r.summary.get(k) for k in TIMING_FIELDS})} for r in records
              if r.status == "finished"]
    write_atomic(out / TIMING_FILE, _csv(timing))


def read_table(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


# ---------------------------------------------------------------------------------------------------------------
# progress


class SweepProgress:
    """Runs done, failed and the expected time left, on stderr (one line per run when stderr is no terminal)."""

    WIDTH = 28

    def __init__(self, total: int, already: int, enabled: bool = True) -> None:
        self.total, self.already, self.enabled = total, already, enabled
        self.done = self.failed = 0
        self.tty = sys.stderr.isatty()
        self.began = time.perf_counter()

    def update(self, finished: bool) -> None:
        self.done += 1
        self.failed += not finished
        if not self.enabled:
            return
        complete = self.already + self.done
        elapsed = time.perf_counter() - self.began
        left = self.total - complete
        eta = elapsed / self.done * left
        bar = "#" * (self.WIDTH * complete // max(self.total, 1))
        line = (f"[{bar:<{self.WIDTH}}] {complete}/{self.total} runs, {self.failed} failed"
                f"{f', {self.already} from before' if self.already else ''}, "
                f"{elapsed:.0f} s elapsed, about {_duration(eta)} left")
        sys.stderr.write(("\r" + line + "\033[K") if self.tty else (line + "\n"))
        if self.tty and left == 0:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds < 120:
        return f"{seconds} s"
    if seconds < 7200:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


# ---------------------------------------------------------------------------------------------------------------
# the driver


@dataclass
class SweepResult:
    out: Path
    records: list[Record]
    ran: int          # runs executed in this call
    wall_s: float

    @property
    def finished(self) -> list[Record]:
        return [r for r in self.records if r.status == "finished"]

    @property
    def failed(self) -> list[Record]:
        return [r for r in self.records if r.status == "failed"]


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _client(scheduler: str | None, workers: int | None):
    """A Dask client: on the cluster at `scheduler`, or on a new local cluster of one-thread worker processes."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as err:  # ValueError: not an address ("missing port number")
            raise UserError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    n = workers or default_workers()
    with dask.config.set({"distributed.scheduler.allowed-failures": WORKER_CRASH_RETRIES}):
        # the scheduler's HTTP routes on a free port (there is no dashboard without bokeh)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                               host="127.0.0.1", silence_logs=logging.ERROR)
        return Client(cluster), cluster


def run_sweep(jobs: list[Job], out: Path, *, scheduler: str | None = None, workers: int | None = None,
              retry_failed: bool = False, progress: bool = True, execute: bool = True) -> SweepResult:
    """Run every job of `jobs` that has no result in `out` yet; returns the records of all jobs in plan order.
    execute=False only reads the folder (the runs without a result stay pending)."""
    most = MAX_WORKERS_PER_CORE * default_workers()
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= most):
        raise UserError(f"--workers must be a positive integer, at most {most} ({MAX_WORKERS_PER_CORE} per core here; "
                        f"each is a process) (got {workers!r})")
    if retry_failed and not execute:  # it would remove the failed runs' folders and run nothing
        raise UserError("--retry-failed must go without --analyse-only (it runs the failed runs again)")
    out = Path(out)
    check_path(out)
    runs = out / RUNS_DIR
    if out.is_dir() and not runs.is_dir() and not (out / PLAN_FILE).exists() and any(out.iterdir()):
        raise UserError(f"--out {out} holds files but no {RUNS_DIR}/ and no {PLAN_FILE}: not a sweep folder; choose "
                        f"a new one")
    try:
        runs.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(f"--out {out}: cannot create the sweep folder ({err.strerror})") from None
    began = time.perf_counter()
    lock = _lock(out)
    try:
        _check_plan(out, jobs)
        _remove_partials(runs)
        records = scan(jobs, runs, retry_failed)
        write_tables(out, records)
        pending = [j for j, r in zip(jobs, records) if r.status == "pending"] if execute else []
        by_id = {r.run_id: r for r in records}
        bar = SweepProgress(len(jobs), len(jobs) - len(pending), progress)
        if pending:
            _run_pending(pending, runs, by_id, bar, scheduler, workers, lambda: write_tables(out, records))
        return SweepResult(out, records, len(pending), time.perf_counter() - began)
    finally:
        lock.close()


def _run_pending(pending: list[Job], runs: Path, by_id: dict[str, Record], bar: SweepProgress,
                 scheduler: str | None, workers: int | None, save: Callable[[], None]) -> None:
    """Keep one run per worker thread in flight (the scheduler would otherwise queue several runs on one worker,
    and a worker that dies would count as a failure of each of them)."""
    from distributed import as_completed

    client, cluster = _client(scheduler, workers)
    token = uuid.uuid4().hex[:8]
    queue = list(reversed(pending))
    futures: dict = {}

    def submit(done: as_completed) -> None:
        slots = max(1, sum(client.nthreads().values()))
        while queue and len(futures) < slots:
            job = queue.pop()
            future = client.submit(execute, job, str(runs), pure=False, key=f"run-{job.run_id}-{token}")
            futures[future] = job
            done.add(future)

    try:
        done = as_completed()
        submit(done)
        for future in done:
            job = futures.pop(future)
            record = by_id[job.run_id]
            try:
                result = future.result()
            except Exception as err:  # the worker died (KilledWorker) or the cluster failed: record it here
                _remove_partials(runs, job.run_id)
                reason = f"worker crashed: {type(err).__name__}: {err}"
                if not (runs / job.run_id).exists():
                    RunFolder(runs / job.run_id).fail(reason)
                result = {"status": "failed", "error": reason}
            record.status = result["status"]
            record.summary = result.get("summary", {})
            record.error = result.get("error", "")
            save()
            bar.update(record.status == "finished")
            submit(done)
    except BaseException:
        for future in futures:
            future.cancel()
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
