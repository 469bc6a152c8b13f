"""The paper's experiments (and the delay study) as sweeps: plan the runs, run them on Dask, analyse the table.

Every experiment module defines
  NAME, TITLE            its command name and one line for --help;
  SIZES                  {"quick": ..., "default": ..., "paper": ...}: what each size runs (see docs/experiments.md);
  plan(size, runs)       the list of sweep Jobs (runs: override of the repetitions or the run count);
  analyse(result, out)   metrics, figures (PNG) and tables written into `out`; returns the headline numbers.
"""

from __future__ import annotations

import importlib
from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any

from cosim.analysis import json_safe
from cosim.errors import UserError
from cosim.rundir import to_json, write_atomic
from cosim.sweep import LoopRun, SweepResult, run_sweep

EXPERIMENTS = ("semd", "clutter", "gaps", "tunnels", "narrowing", "box", "robot_corridor", "delay")
SIZE_NAMES = ("quick", "default", "paper")
RESULTS_FILE = "results.json"
MAX_RUNS = 100_000  # runs of one sweep (the largest paper size plans 2 592)


def module(name: str) -> ModuleType:
    if name not in EXPERIMENTS:
        raise UserError(f"experiment must be one of {', '.join(EXPERIMENTS)} (got {name!r})")
    return importlib.import_module(f"cosim.experiments.{name}")


def run_experiment(name: str, out: Path, size: str = "default", runs: int | None = None,
                   scheduler: str | None = None, workers: int | None = None, retry_failed: bool = False,
                   progress: bool = True, keep_logs: bool = False,
                   execute: bool = True) -> tuple[SweepResult, dict[str, Any]]:
    """Plan, sweep and analyse one experiment into `out`; results.json holds the headline numbers.
    execute=False analyses the runs that are finished without starting any.
    keep_logs: keep each closed-loop run's LCM log (large: about 3 MB per simulated second in clutter)."""
    if size not in SIZE_NAMES:
        raise UserError(f"size must be one of {', '.join(SIZE_NAMES)} (got {size!r})")
    if runs is not None and (isinstance(runs, bool) or not isinstance(runs, int) or runs < 1):
        raise UserError(f"--runs must be a positive integer (got {runs!r})")
    exp = module(name)
    if runs is not None:  # checked before the plan is made: a plan of 10^8 runs does not fit in memory
        configurations = len(exp.plan(size, 1))
        if runs * configurations > MAX_RUNS:
            raise UserError(f"--runs must be at most {MAX_RUNS // configurations} for {name} at size {size} "
                            f"({configurations} configurations, at most {MAX_RUNS} runs in one sweep) (got {runs})")
    jobs = exp.plan(size, runs)
    if keep_logs:
        jobs = [replace(j, config=replace(j.config, keep_log=True)) if isinstance(j.config, LoopRun) else j
                for j in jobs]
    result = run_sweep(jobs, out, scheduler=scheduler, workers=workers, retry_failed=retry_failed,
                       progress=progress, execute=execute)
    try:
        headline = exp.analyse(result, Path(out))
    except FileNotFoundError as err:  # a finished run folder that lost a file (summary.json says finished)
        raise UserError(f"a finished run lost a file the analysis reads ({err}); remove its run folder to run it "
                        f"again") from None
    headline = json_safe({"experiment": name, "size": size, "runs_planned": len(jobs),
                          "runs_finished": len(result.finished), "runs_failed": len(result.failed),
                          "runs_pending": len(result.records) - len(result.finished) - len(result.failed), **headline})
    write_atomic(Path(out) / RESULTS_FILE, to_json(headline))
    return result, headline
