"""Narrowing tunnel (paper Fig. A.3) against the INT->WTA neighbour count n_connect: a staircase corridor from
15 a.u. down to 1.5 a.u. (environments-spec 2.4); the robot starts at (1, 0) facing down the corridor.

Metrics (environments-spec 4.9): x_min, the most negative x reached before the robot first heads back (x rises
more than 1 m above its running minimum) inside the corridor, and the centre-line width of the section that holds
x_min. A turn in the start room, before the corridor, is not a heading back here (the spec's rule counts it, and a
robot that turns round at the start and then drives down the corridor would score the start room). The paper
expects, with n_connect = 4, no entry into sections of 10 a.u. or less; the smallest passable angle is
(2 n_connect + 1) x 2.2 degrees.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.experiments.common import au, finished, loop_job, trajectory
from cosim.rundir import write_atomic
from cosim.sweep import Job, SweepResult
from world.environments import NARROWING_SECTIONS

NAME = "narrowing"
TITLE = "narrowing tunnel: how far the robot goes against the INT->WTA neighbour count"
TURN_BACK_M = 1.0
CORRIDOR_X = NARROWING_SECTIONS[0][0]  # the start room ends and the corridor begins here [m]


@dataclass(frozen=True)
class Size:
    n_connect: tuple[int, ...]
    repetitions: int
    cap_s: float


SIZES = {
    "quick": Size((4,), 1, 4.0),
    "default": Size((0, 2, 4), 2, 90.0),
    "paper": Size((0, 1, 2, 3, 4), 3, 300.0),
}


def plan(size_name: str, runs: int | None = None) -> list[Job]:
    size = SIZES[size_name]
    return [loop_job(f"nc{n}-r{rep}", {"n_connect": n, "repetition": rep}, {"environment": "narrowing"}, size.cap_s,
                     {"parameters": {"n_connect": float(n)}})
            for n in size.n_connect for rep in range(runs or size.repetitions)]


def deepest(x: np.ndarray) -> tuple[float, bool]:
    """x_min before the first turning back in the corridor, and whether the robot turned back."""
    running = np.minimum.accumulate(x)
    back = np.flatnonzero((x > running + TURN_BACK_M) & (running < CORRIDOR_X))
    return (float(running[back[0]]), True) if back.size else (float(running[-1]), False)


def section_width(x: float) -> float:
    """Centre-line width [m] of the section holding x (the start room beyond x = 3)."""
    for x0, x1, w in NARROWING_SECTIONS:
        if x0 <= x <= x1:
            return w
    return NARROWING_SECTIONS[0][2] if x > NARROWING_SECTIONS[0][1] else NARROWING_SECTIONS[-1][2]


def analyse(result: SweepResult, out: Path) -> dict[str, Any]:
    runs = []
    for r in finished(result):
        x_min, turned = deepest(trajectory(out, r.run_id)["x"])
        runs.append({"run_id": r.run_id, "n_connect": r.params["n_connect"], "x_min_m": x_min, "turned_back": turned,
                     "narrowest_entered_au": au(section_width(x_min)), "outcome": r.summary["outcome"]})
    lines = ["run_id,n_connect,x_min_m,turned_back,narrowest_entered_au,outcome"]
    lines += [",".join(str(r[k]) for k in ("run_id", "n_connect", "x_min_m", "turned_back", "narrowest_entered_au",
                                          "outcome")) for r in runs]
    write_atomic(out / "narrowing.csv", "\n".join(lines) + "\n")
    by_n = {}
    for n in sorted({r["n_connect"] for r in runs}):
        sel = [r for r in runs if r["n_connect"] == n]
        by_n[str(n)] = {"runs": len(sel), "x_min_m": [r["x_min_m"] for r in sel],
                        "narrowest_entered_au": [r["narrowest_entered_au"] for r in sel],
                        "smallest_passable_angle_deg": (2 * n + 1) * 2.2}
    if runs:
        _figure(out, runs)
    return {"by_n_connect": by_n, "paper": "with n_connect = 4 the robot does not enter sections of 10 a.u. or less"}


def _figure(out: Path, runs: list[dict]) -> None:
    from cosim.experiments import figures

    fig, (ax,) = figures.panel()
    ax.scatter([r["n_connect"] for r in runs], [r["narrowest_entered_au"] for r in runs], color="black", s=12)
    ax.axhline(10.0, color="grey", lw=0.5, ls=":")
    ax.set_xlabel("INT->WTA neighbours n_connect")
    ax.set_ylabel("narrowest section entered (a.u.)")
    figures.save(fig, out / "narrowing.png")
