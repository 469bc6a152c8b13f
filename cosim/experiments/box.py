"""Empty box (paper Fig. A.4 and the text's "mean clearance of ~6 a.u."): the 6x6 m box with 0.5 m walls
(environments-spec 2.5), start (0, 0) facing +x; fixed intersaccadic speeds 0.5-2.5 a.u./s against the adaptive
speed, and the adaptive agent with other facilitation time constants tau_fac.

Clearance (environments-spec 4.10, clean): per sample, the distance from the 40x40 cm body edge to the nearest inner
wall face = clearance to the surface minus 0.2 m; its mean and minimum over the run, in a.u. Also the distance of
the reference point to the nearest wall centre-line (surface + 0.1 m). The authors' swept-area envelope value is
not reproduced (their script ignored the y walls; see the spec).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.analysis import mean_interval
from cosim.experiments.common import au, finished, loop_job
from cosim.rundir import write_atomic
from cosim.sweep import Job, SweepResult

NAME = "box"
TITLE = "empty box: wall clearance against fixed speeds, adaptive speed and tau_fac"
BODY_HALF_M = 0.2
HALF_WALL_M = 0.1
FIXED_SPEEDS_AU_S = (0.5, 1.0, 1.5, 2.0, 2.5)
TAU_FAC_MS = (5.0, 20.0)   # the default is 10 ms (the adaptive runs)


@dataclass(frozen=True)
class Size:
    speeds_au_s: tuple[float, ...]
    tau_fac_ms: tuple[float, ...]
    repetitions: int
    cap_s: float


SIZES = {
    "quick": Size((2.5,), (), 1, 4.0),
    "default": Size(FIXED_SPEEDS_AU_S, TAU_FAC_MS, 2, 60.0),
    "paper": Size(FIXED_SPEEDS_AU_S, TAU_FAC_MS, 3, 120.0),
}


def _configs(size: Size) -> list[tuple[str, dict[str, Any], dict[str, float]]]:
    out = [("adaptive", {"speed": "adaptive", "speed_au_s": None, "tau_fac_ms": 10.0}, {})]
    out += [(f"fixed{v:g}", {"speed": "fixed", "speed_au_s": v, "tau_fac_ms": 10.0},
             {"velocity_gain": 0.0, "max_velocity": v * 0.4}) for v in size.speeds_au_s]
    out += [(f"taufac{t:g}", {"speed": "adaptive", "speed_au_s": None, "tau_fac_ms": t}, {"tau_fac": t})
            for t in size.tau_fac_ms]
    return out


def plan(size_name: str, runs: int | None = None) -> list[Job]:
    size = SIZES[size_name]
    return [loop_job(f"{label}-r{rep}", {"config": label, **params, "repetition": rep}, {"environment": "box"},
                     size.cap_s, {"parameters": overrides} if overrides else None)
            for label, params, overrides in _configs(size) for rep in range(runs or size.repetitions)]


def analyse(result: SweepResult, out: Path) -> dict[str, Any]:
    rows = [{"config": r.params["config"], "edge_mean_au": au(r.summary["clearance_surface_mean_m"] - BODY_HALF_M),
             "edge_min_au": au(r.summary["clearance_surface_min_m"] - BODY_HALF_M),
             "centre_line_mean_au": au(r.summary["clearance_surface_mean_m"] + HALF_WALL_M),
             "speed_au_s": r.summary["mean_speed_au_s"]} for r in finished(result)]
    configs = list(dict.fromkeys(r["config"] for r in rows))
    by_config = {}
    lines = ["config,runs,edge_mean_au,edge_mean_lo,edge_mean_hi,edge_min_au,centre_line_mean_au,speed_au_s"]
    for c in configs:
        sel = [r for r in rows if r["config"] == c]
        m = mean_interval([r["edge_mean_au"] for r in sel])
        entry = {"runs": len(sel), "edge_clearance_mean_au": m[0], "edge_clearance_ci95": [m[1], m[2]],
                 "edge_clearance_min_au": min(r["edge_min_au"] for r in sel),
                 "centre_line_clearance_mean_au": sum(r["centre_line_mean_au"] for r in sel) / len(sel),
                 "speed_au_s": sum(r["speed_au_s"] for r in sel) / len(sel)}
        by_config[c] = entry
        lines.append(",".join(str(v) for v in (c, len(sel), m[0], m[1], m[2], entry["edge_clearance_min_au"],
                                               entry["centre_line_clearance_mean_au"], entry["speed_au_s"])))
    write_atomic(out / "box.csv", "\n".join(lines) + "\n")
    if by_config:
        _figure(out, by_config)
    return {"by_config": by_config, "paper": {"mean_clearance_au": 6.0}}


def _figure(out: Path, by_config: dict[str, dict]) -> None:
    from cosim.experiments import figures

    fig, (ax,) = figures.panel()
    names = list(by_config)
    values = np.array([by_config[n]["edge_clearance_mean_au"] for n in names])
    lo, hi = np.array([by_config[n]["edge_clearance_ci95"] for n in names], dtype=float).T  # nan with one run
    ax.bar(range(len(names)), values, color="grey", yerr=[values - lo, hi - values], capsize=2,
           error_kw={"lw": 0.8}, label="ours, 95 % interval")
    ax.axhline(6.0, color="black", lw=0.8, ls=":", label="paper ~6 a.u.")
    ax.set_xticks(range(len(names)), names, rotation=45, ha="right")
    ax.set_ylabel("mean wall clearance,\nbody edge (a.u.)")
    ax.set_ylim(0, 7.6)  # room for the legend above the bars and the paper's line
    ax.legend(frameon=False, loc="upper center", ncols=2)
    figures.save(fig, out / "box_clearance.png")
