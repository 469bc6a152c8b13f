"""Delay sensitivity (new): success rate, mean clearance and collisions per minute against the perception-to-action
delay, added on the sensor path (camera -> SNN), on the motor path (SNN -> wheels) or split half and half over
both, at three obstacle densities of the cluttered arena.

The delay d is the total added perception-to-action delay (on top of the one camera period every event waits, the
timing rule of docs/cosim.md); "both" puts d/2 on each path so that the three curves share their x axis. d = 0 is
one set of runs shared by the three paths. Run k at a density has the same layout and the same Poisson drive at
every delay and on every path (seed from density and k only), so the curves differ by the delay alone.

Per point: success = no collision before the cap (Wilson 95 % interval); mean clearance to the nearest obstacle
surface over the run (mean and normal 95 % interval over runs); collisions per simulated minute = collisions /
total simulated time of the runs (a run stops at its collision; Poisson 95 % interval); also the maximum distance
from the start, the mean speed and the fraction of motor commands that are turns (the saccades and the Poisson
turns; mean and 95 % interval over runs).

Plant: nominal (realised = commanded, 1 m/s between turns). With the NRP gains (0.354 m/s) 152 runs of 20 s gave
no collision at any delay: the slow robot meets too few obstacles in a short run to show the delay's effect.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.analysis import Proportion, mean_interval, poisson_rate_interval
from cosim.experiments.common import MOTOR, finished, loop_job
from cosim.recorder import MOTOR_COLUMNS
from cosim.rundir import write_atomic
from cosim.sweep import Job, SweepResult

NAME = "delay"
TITLE = "delay sensitivity: success, clearance and collisions per minute against the perception-to-action delay"
PATHS = ("sensor", "motor", "both")
PLANT = "nominal"


@dataclass(frozen=True)
class Size:
    delays_ms: tuple[float, ...]
    densities: tuple[float, ...]   # paper pixel measure
    runs_per_point: int
    cap_s: float


DELAYS_MS = (0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)   # the study's delay axis (issue 7)
DENSITIES = (0.05, 0.15, 0.30)
# default: every delay, 30 runs per point (1710 runs of 30 s, about 2 h with 2 workers on this machine);
# "paper" doubles the simulated time per run.
SIZES = {
    "quick": Size((0.0, 200.0), (0.30,), 1, 3.0),
    "default": Size(DELAYS_MS, DENSITIES, 30, 30.0),
    "paper": Size(DELAYS_MS, DENSITIES, 30, 60.0),
}


def _relay(path: str, delay_ms: float) -> dict[str, Any]:
    if path == "sensor":
        return {"sensor": {"delay_ms": delay_ms}}
    if path == "motor":
        return {"motor": {"delay_ms": delay_ms}}
    return {"sensor": {"delay_ms": delay_ms / 2}, "motor": {"delay_ms": delay_ms / 2}}


def plan(size_name: str, runs: int | None = None) -> list[Job]:
    """runs overrides the runs per point."""
    size = SIZES[size_name]
    n = runs or size.runs_per_point
    jobs = []
    for k in range(n):   # repetitions outermost: a sweep stopped early has about as many runs at every point
        for density in size.densities:
            for delay in size.delays_ms:
                for path in (("none",) if delay == 0 else PATHS):
                    run_id = f"d{round(100 * density):02d}-{path}-{delay:g}ms-{k:03d}"
                    params = {"density": density, "path": path, "delay_ms": delay, "index": k}
                    jobs.append(loop_job(run_id, params, {"environment": "clutter", "density": density},
                                         size.cap_s, relay=_relay(path, delay) if delay else None,
                                         seed_key=f"delay-density{density:g}-run{k}", plant=PLANT))
    return jobs


def _point(rows: list[dict[str, Any]]) -> dict[str, Any]:
    k = sum(r["collided"] for r in rows)
    success = Proportion(len(rows) - k, len(rows))
    exposure_min = sum(r["time_s"] for r in rows) / 60.0
    clearance = mean_interval([r["clearance_au"] for r in rows])
    distance = mean_interval([r["max_distance_au"] for r in rows])
    speed = mean_interval([r["speed_au_s"] for r in rows])
    turning = mean_interval([r["turning_fraction"] for r in rows])
    return {"runs": len(rows), "success": success.value, "success_ci95": list(success.interval),
            "clearance_surface_au": clearance[0], "clearance_ci95": [clearance[1], clearance[2]],
            "max_distance_au": distance[0], "max_distance_ci95": [distance[1], distance[2]],
            "speed_au_s": speed[0], "speed_ci95": [speed[1], speed[2]],
            "turning_fraction": turning[0], "turning_ci95": [turning[1], turning[2]],
            "collisions": k, "exposure_min": exposure_min,
            "collisions_per_min": k / exposure_min if exposure_min > 0 else None,
            "collisions_per_min_ci95": list(poisson_rate_interval(k, exposure_min))}


def turning_fraction(motor_csv: Path) -> float:
    """The fraction of the brain's motor commands that are turns (turning state != 0)."""
    turning = np.loadtxt(motor_csv, delimiter=",", skiprows=1, usecols=MOTOR_COLUMNS.index("turning"), ndmin=1)
    return float(np.mean(turning != 0)) if turning.size else math.nan


def analyse(result: SweepResult, out: Path) -> dict[str, Any]:
    rows = [{"density": r.params["density"], "path": r.params["path"], "delay_ms": r.params["delay_ms"],
             "collided": r.summary["outcome"] == "collided", "time_s": r.summary["time_s"],
             "clearance_au": r.summary["clearance_surface_mean_au"], "max_distance_au": r.summary["max_distance_au"],
             "speed_au_s": r.summary["mean_speed_au_s"],
             "turning_fraction": turning_fraction(out / "runs" / r.run_id / MOTOR)} for r in finished(result)]
    curves: dict[str, dict[str, list[dict[str, Any]]]] = {}
    lines = ["density,path,delay_ms,runs,success,success_lo,success_hi,clearance_surface_au,clearance_lo,"
             "clearance_hi,collisions,exposure_min,collisions_per_min,cpm_lo,cpm_hi,max_distance_au,speed_au_s,"
             "turning_fraction"]
    for density in sorted({r["density"] for r in rows}):
        at = [r for r in rows if r["density"] == density]
        zero = [r for r in at if r["delay_ms"] == 0]
        curves[f"{density:g}"] = {}
        for path in PATHS:
            points = []
            for delay in sorted({r["delay_ms"] for r in at}):
                sel = zero if delay == 0 else [r for r in at if r["path"] == path and r["delay_ms"] == delay]
                if not sel:
                    continue
                p = {"delay_ms": delay, **_point(sel)}
                points.append(p)
                lines.append(",".join(str(v) for v in (
                    density, path, delay, p["runs"], p["success"], *p["success_ci95"], p["clearance_surface_au"],
                    *p["clearance_ci95"], p["collisions"], p["exposure_min"], p["collisions_per_min"],
                    *p["collisions_per_min_ci95"], p["max_distance_au"], p["speed_au_s"], p["turning_fraction"])))
            curves[f"{density:g}"][path] = points
    write_atomic(out / "delay_points.csv", "\n".join(lines) + "\n")
    if rows:
        _figures(out, curves)
    return {"curves": curves, "pooled_over_paths": _pooled_over_paths(rows)}


def _pooled_over_paths(rows: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Per density and delay, the runs of the three paths together (the paths agree within their intervals, so
    pooling triples the runs behind each delay's interval); d = 0 is its one shared set."""
    pooled: dict[str, list[dict[str, Any]]] = {}
    for density in sorted({r["density"] for r in rows}):
        at = [r for r in rows if r["density"] == density]
        pooled[f"{density:g}"] = [{"delay_ms": d, **_point([r for r in at if r["delay_ms"] == d])}
                                  for d in sorted({r["delay_ms"] for r in at})]
    return pooled


def _figures(out: Path, curves: dict[str, dict[str, list[dict]]]) -> None:
    """One row of panels per density, one column per metric; the three paths side by side at each delay."""
    from cosim.experiments import figures

    metrics = (("success", "success_ci95", "success rate"),
               ("clearance_surface_au", "clearance_ci95", "mean clearance to surface (a.u.)"),
               ("collisions_per_min", "collisions_per_min_ci95", "collisions per minute"),
               ("max_distance_au", "max_distance_ci95", "max. distance from start (a.u.)"),
               ("turning_fraction", "turning_ci95", "fraction of commands turning"))
    fig, axes = figures.panel(2.4, 2.0, ncols=len(metrics), nrows=len(curves))
    styles = {"sensor": ("tab:blue", "o", 0.88), "motor": ("tab:red", "s", 1.0), "both": ("black", "^", 1.13)}
    for row, (density, by_path) in enumerate(curves.items()):
        for col, (key, ci, label) in enumerate(metrics):
            ax = axes[row * len(metrics) + col]
            for path, points in by_path.items():
                colour, marker, shift = styles[path]
                x = np.array([p["delay_ms"] for p in points], dtype=float)
                y = np.array([np.nan if p[key] is None else p[key] for p in points], dtype=float)
                lo = np.array([np.nan if p[ci][0] is None else p[ci][0] for p in points], dtype=float)
                hi = np.array([np.nan if p[ci][1] is None else p[ci][1] for p in points], dtype=float)
                xs = np.maximum(x, 1.0) * shift   # log axis: d = 0 drawn at 1 ms; paths set apart to be seen
                err = np.clip(np.nan_to_num([y - lo, hi - y]), 0.0, None)   # bounds a hair inside by rounding
                ax.errorbar(xs, y, yerr=err, color=colour, marker=marker, ms=3, lw=1, capsize=2, label=path)
            ax.set_xscale("log")
            ax.set_ylabel(label)
            if row == len(curves) - 1:
                ax.set_xlabel("added delay (ms; 0 drawn at 1)")
            if col == 0:
                ax.set_title(f"{100 * float(density):g} % clutter", loc="left", fontsize=figures.RC["axes.titlesize"])
    axes[0].legend(frameon=False, fontsize=6, loc="lower left")
    figures.save(fig, out / "delay_sensitivity.png")
