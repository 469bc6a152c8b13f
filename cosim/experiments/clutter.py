"""Cluttered arena (paper Fig. 2f, 2i, A.5, A.6, A.7): success rate, event time, clearance, maximum distance and
speed against obstacle density, with adaptive speed and with the fixed speed 2.5 a.u./s (1 m/s command).

Layouts as the authors drew them (environments-spec 2.1): N obstacles of 1x1 m on the 2.5 cm grid of the 50x50 m
arena without walls, clear square round the start. N covers 1..499 evenly (stratified: run i of n gets
N = 1 + floor((i + 1/2) * 499 / n), the same distribution as the authors' uniform draw with less scatter); the
fixed-speed set runs on adaptive layouts spread evenly over the same range (paired: same layout, same seed). Density is recorded in both measures: the
authors' JPEG pixel count ("paper", the axis of every figure) and the true covered fraction.

Metrics (environments-spec 4): outcome class (collision / left arena / time over; success = no collision),
authors' success rate = unweighted mean of 12 overlapping density windows (empty windows count 0) beside the clean
pooled fraction with its Wilson 95 % interval; event time; mean clearance to the nearest obstacle centre (authors)
and surface (clean) with the authors' exponential fit; maximum distance from the start (5 % bins); mean speed
(clean: path / t_event / 0.4 m; authors: path plus the closing segment back to the start, x2 for 0.5 m a.u.).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.analysis import Proportion, authors_success_bins, binned, exp_fit, finite, linear_fit
from cosim.experiments.common import finished, loop_job, trajectory
from cosim.rundir import RunFolder, write_atomic
from cosim.sweep import Job, LoopRun, SweepResult, closed_loop

NAME = "clutter"
TITLE = "cluttered arena: success, clearance, distance and speed against obstacle density (adaptive and fixed speed)"
MAX_OBSTACLES = 499
FIXED_COMMAND_M_S = 1.0   # 2.5 a.u./s
PAPER = {"adaptive_success_mean": 0.81, "fixed_success_mean": 0.76, "min_success": 0.60, "min_success_at": 0.22,
         "clearance_start_au": 25.0, "clearance_floor_au": 5.0, "clearance_flat_above": 0.15}


@dataclass(frozen=True)
class Size:
    adaptive_runs: int
    fixed_runs: int
    cap_s: float


SIZES = {
    "quick": Size(3, 2, 4.0),
    "default": Size(20, 14, 90.0),
    "paper": Size(100, 70, 1200.0),
}


def obstacle_counts(n: int) -> list[int]:
    """N for runs 0..n-1: evenly spread over 1..499."""
    return [1 + int((i + 0.5) * MAX_OBSTACLES / n) for i in range(n)]


def paired_indices(n_adaptive: int, n: int) -> list[int]:
    """Which adaptive layouts a set of n runs uses: all of them, or n spread evenly over the density range."""
    return [int((j + 0.5) * n_adaptive / n) for j in range(n)]


def run_with_density(job: LoopRun, folder: RunFolder) -> dict[str, Any]:
    """A closed-loop run plus the two density measures of its layout."""
    from world import World

    summary = closed_loop(job, folder)
    world = World(job.run.world)
    summary["experiment"] = {"density_paper": world.density_paper, "density_true": world.density_true,
                             "obstacles": world.layout.obstacle_count}
    return summary


def plan(size_name: str, runs: int | None = None) -> list[Job]:
    """runs overrides the adaptive run count; the fixed set keeps the paper's ratio 70/100."""
    size = SIZES[size_name]
    n_adaptive = runs or size.adaptive_runs
    n_fixed = max(1, round(n_adaptive * 0.7)) if runs else size.fixed_runs
    counts = obstacle_counts(n_adaptive)
    jobs = []
    for speed, n, brain in (("adaptive", n_adaptive, {}),
                            ("fixed", n_fixed, {"parameters": {"velocity_gain": 0.0,
                                                               "max_velocity": FIXED_COMMAND_M_S}})):
        for i in paired_indices(n_adaptive, n):
            count = counts[i]
            layout = f"clutter-n{count}-i{i}"
            job = loop_job(f"{speed}-{i:03d}-n{count}", {"speed": speed, "index": i, "obstacles": count},
                           {"environment": "clutter", "obstacle_count": count}, size.cap_s, brain, seed_key=layout)
            jobs.append(Job(job.run_id, job.params, job.config, run_with_density))
    return sorted(jobs, key=_spread_order(n_adaptive, n_fixed))


def _radical_inverse(m: int) -> float:
    """m's binary digits mirrored behind the point (van der Corput): m = 1, 2, 3, 4 give 1/2, 1/4, 3/4, 1/8."""
    value, scale = 0.0, 0.5
    while m:
        value += scale * (m & 1)
        m, scale = m >> 1, scale / 2
    return value


def _spread_order(n_adaptive: int, n_fixed: int):
    """The order runs are started in: each set's positions in bit-reversed order (of 100 runs: 0, 64, 32, 96, 16,
    ...: the density range filled coarse to fine), the two sets interleaved, so a sweep stopped early has runs
    spread over the whole range in both sets."""
    fixed_positions = {i: m for m, i in enumerate(paired_indices(n_adaptive, n_fixed))}

    def key(job: Job) -> tuple[float, int]:
        adaptive = job.params["speed"] == "adaptive"
        m = job.params["index"] if adaptive else fixed_positions[job.params["index"]]
        return _radical_inverse(m), 0 if adaptive else 1
    return key


# ---------------------------------------------------------------------------------------------------------------
# analysis


def _runs(result: SweepResult, out: Path) -> list[dict[str, Any]]:
    rows = []
    for r in finished(result):
        s = r.summary
        traj = trajectory(out, r.run_id)
        closing = float(np.hypot(traj["x"][-1] - traj["x"][0], traj["y"][-1] - traj["y"][0]))
        t = s["time_s"]
        rows.append({"run_id": r.run_id, "speed": r.params["speed"], "obstacles": r.params["obstacles"],
                     "density_paper": s["experiment"]["density_paper"], "density_true": s["experiment"]["density_true"],
                     "outcome": s["outcome"], "success": s["outcome"] != "collided", "time_s": t,
                     "clearance_centre_au": s["clearance_centre_mean_au"],
                     "clearance_surface_au": s["clearance_surface_mean_au"],
                     "max_distance_au": s["max_distance_au"], "speed_au_s": s["mean_speed_au_s"],
                     "speed_authors_au_s": (s["path_length_m"] + closing) / t * 2.0 if t > 0 else math.nan})
    return rows


def _set_metrics(rows: list[dict[str, Any]]) -> dict[str, Any]:
    if not rows:
        return {"runs": 0}
    d = [r["density_paper"] for r in rows]
    ok = [r["success"] for r in rows]
    bins = authors_success_bins(d, ok)
    bins_true = authors_success_bins([r["density_true"] for r in rows], ok)
    pooled = Proportion(sum(ok), len(ok))
    lo, hi = pooled.interval
    filled = bins.runs > 0
    worst = int(np.argmin(np.where(filled, bins.rate, np.inf))) if filled.any() else 0
    classes = {c: sum(r["outcome"] == c for r in rows) for c in ("collided", "left_arena", "timed_out")}
    low_clear = [(r["density_paper"], r["clearance_centre_au"]) for r in rows
                 if r["clearance_centre_au"] is not None and r["clearance_centre_au"] <= 30]
    fit = exp_fit(*zip(*low_clear)) if len(low_clear) >= 3 else None
    speed_fit = linear_fit(d, [r["speed_au_s"] for r in rows])
    speed_fit_true = linear_fit([r["density_true"] for r in rows], [r["speed_au_s"] for r in rows])
    edges = np.arange(0.0, 0.45, 0.05)
    return {
        "runs": len(rows), "outcomes": classes, "density_paper_max": max(d),
        "success_authors_mean_12_bins": bins.authors_mean,
        "success_authors_mean_12_bins_true_density": bins_true.authors_mean,
        "success_pooled": pooled.value, "success_pooled_ci95": [lo, hi],
        "success_bins": [{"centre": float(c), "rate": float(v), "runs": int(n)}
                         for c, v, n in zip(bins.centres, bins.rate, bins.runs)],
        "min_filled_bin_success": float(bins.rate[worst]), "min_filled_bin_at": float(bins.centres[worst]),
        "clearance_fit": None if fit is None else {"a": fit.a, "b": fit.b, "c": fit.c, "r2": finite(fit.r2),
                                                  "at_0": float(fit(0.0)), "at_15pct": float(fit(0.15)),
                                                  "at_30pct": float(fit(0.30))},
        "clearance_centre_bins_au": binned(d, [_num(r["clearance_centre_au"]) for r in rows], edges),
        "clearance_surface_bins_au": binned(d, [_num(r["clearance_surface_au"]) for r in rows], edges),
        "max_distance_bins_au": binned(d, [r["max_distance_au"] for r in rows], edges),
        "speed_bins_au_s": binned(d, [r["speed_au_s"] for r in rows], edges),
        "speed_fit_au_s": None if speed_fit is None else {"slope_per_unit_density": speed_fit[0],
                                                          "intercept": speed_fit[1]},
        "speed_fit_true_density_au_s": None if speed_fit_true is None else {
            "slope_per_unit_density": speed_fit_true[0], "intercept": speed_fit_true[1]},
        "speed_bins_true_density_au_s": binned([r["density_true"] for r in rows], [r["speed_au_s"] for r in rows],
                                               np.arange(0.0, 0.225, 0.025)),
        "speed_mean_au_s": float(np.mean([r["speed_au_s"] for r in rows])),
        "speed_authors_mean_au_s": float(np.nanmean([r["speed_authors_au_s"] for r in rows])),
    }


def _num(value: float | None) -> float:
    return math.nan if value is None else float(value)


def analyse(result: SweepResult, out: Path) -> dict[str, Any]:
    rows = _runs(result, out)
    columns = list(rows[0]) if rows else ["run_id"]
    lines = [",".join(columns)] + [",".join(_cell(r[c]) for c in columns) for r in rows]
    write_atomic(out / "clutter_runs.csv", "\n".join(lines) + "\n")
    sets = {speed: [r for r in rows if r["speed"] == speed] for speed in ("adaptive", "fixed")}
    metrics = {speed: _set_metrics(sel) for speed, sel in sets.items()}
    if rows:
        _figures(out, sets, metrics)
    return {"paper": PAPER, **metrics}


def _cell(v: Any) -> str:
    if v is None:
        return ""
    return repr(v) if isinstance(v, float) else str(v)


def _figures(out: Path, sets: dict[str, list[dict]], metrics: dict[str, dict]) -> None:
    from cosim.experiments import figures

    for speed, rows in sets.items():   # Fig. 2f / A.6 top: event time against density by outcome
        if not rows:
            continue
        fig, (ax,) = figures.panel()
        for outcome, colour in figures.OUTCOME_COLOURS.items():
            sel = [r for r in rows if r["outcome"] == outcome]
            ax.scatter([100 * r["density_paper"] for r in sel], [r["time_s"] / 60 for r in sel], s=10, c=colour,
                       label=figures.OUTCOME_LABELS[outcome])
        ax.set_xlabel("obstacle density (%, pixel measure)")
        ax.set_ylabel("event time (min, simulated)")
        ax.set_title(f"{speed} speed: time of collision / leaving / time over")
        ax.legend(frameon=False)
        figures.save(fig, out / f"clutter_event_time_{speed}.png")

    fig, (ax,) = figures.panel()   # Fig. 2i: success rate over the 12 windows
    for speed, colour in (("adaptive", "black"), ("fixed", "grey")):
        m = metrics[speed]
        if m.get("runs"):
            bins = m["success_bins"]
            ax.plot([100 * b["centre"] for b in bins], [100 * b["rate"] for b in bins], "-o", ms=3, color=colour,
                    label=f"{speed}: mean of bins {100 * m['success_authors_mean_12_bins']:.0f} %")
    ax.set_xlabel("obstacle density (%, pixel measure)")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 105)
    ax.legend(frameon=False)
    figures.save(fig, out / "clutter_success.png")

    rows = sets["adaptive"] or sets["fixed"]
    m = metrics["adaptive"] if sets["adaptive"] else metrics["fixed"]
    panels = (("clearance_centre_au", "mean clearance to obstacle centre (a.u.)", "clutter_clearance.png"),
              ("max_distance_au", "maximum distance from start (a.u.)", "clutter_max_distance.png"),
              ("speed_au_s", "mean velocity (a.u./s)", "clutter_velocity.png"))
    for key, label, name in panels:   # Fig. A.5a, A.5b, A.7 (the velocity also against the true coverage)
        fig, axes = figures.panel(ncols=2 if key == "speed_au_s" else 1)
        ax = axes[0]
        for outcome, colour in figures.OUTCOME_COLOURS.items():
            sel = [r for r in rows if r["outcome"] == outcome and r[key] is not None]
            for axis, measure in zip(axes, ("density_paper", "density_true")):
                axis.scatter([100 * r[measure] for r in sel], [r[key] for r in sel], s=10, c=colour,
                             label=figures.OUTCOME_LABELS[outcome])
        if len(axes) > 1:
            axes[1].set_xlabel("true covered area (%)")
            axes[1].set_ylabel(label)
        if key == "clearance_centre_au" and m.get("clearance_fit"):
            f = m["clearance_fit"]
            xs = np.linspace(0, max(r["density_paper"] for r in rows), 100)
            ax.plot(100 * xs, f["a"] * np.exp(-f["b"] * xs) + f["c"], color="black", lw=1,
                    label=f"a exp(-b d) + c, R2 {f['r2'] if f['r2'] is None else round(f['r2'], 2)}")
        ax.set_xlabel("obstacle density (%, pixel measure)")
        ax.set_ylabel(label)
        ax.legend(frameon=False)
        figures.save(fig, out / name)
