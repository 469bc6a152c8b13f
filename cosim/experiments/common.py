"""What the closed-loop experiments share: how a run is configured, seeded and read back.

Every paper experiment runs with the NRP plant gains (realised speed 0.354 x command, yaw rate 0.843 x command,
model-spec 4.4): the paper's agent had that plant, and its speeds (0.72-0.79 a.u./s) are only comparable with it.
The brain is the FMI 3.0 FMU, as in `cosim run`. A run's seed (world layout, Poisson sources, relay) follows from
its factors only, never from its position in the plan or the worker that runs it.
"""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Any

import numpy as np

from cosim.sweep import Job, LoopRun, closed_loop
from world import AU_M

PLANT = "nrp"
TRAJECTORY = "trajectory.csv"
MOTOR = "motor.csv"


def seed_of(text: str) -> int:
    return zlib.crc32(text.encode())


def loop_job(run_id: str, params: dict[str, Any], world: dict[str, Any], duration_s: float,
             brain: dict[str, Any] | None = None, relay: dict[str, Any] | None = None,
             seed_key: str | None = None, plant: str = PLANT) -> Job:
    """A closed-loop job. world: WorldConfig fields; brain: BrainConfig fields (parameters=... for overrides);
    relay: {'sensor': {...LinkConfig}, 'motor': {...}}; seed_key: the text the seed is drawn from (default run_id,
    so runs that share a seed_key see the same layout and the same Poisson drive); plant: the gains preset."""
    from cosim.config import BrainConfig, LinkConfig, RelayConfig, RunConfig
    from world import RobotConfig, WorldConfig

    seed = seed_of(seed_key or run_id)
    world_cfg = WorldConfig(seed=seed, robot=RobotConfig(gains=plant), **world)
    relay = relay or {}
    relay_cfg = RelayConfig(sensor=LinkConfig(**relay.get("sensor", {})), motor=LinkConfig(**relay.get("motor", {})),
                            seed=seed)
    brain_cfg = BrainConfig(seed=seed, **(brain or {}))
    config = RunConfig(world=world_cfg, relay=relay_cfg, brain=brain_cfg, duration_s=duration_s)
    return Job(run_id, {**params, "seed": seed, "duration_s": duration_s}, LoopRun(config), closed_loop)


def trajectory(out: Path, run_id: str) -> dict[str, np.ndarray]:
    """The run's trajectory.csv as named columns (t_us, x, y, yaw, ... in metres and radians)."""
    path = Path(out) / "runs" / run_id / TRAJECTORY
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: np.atleast_1d(data[name]) for name in data.dtype.names}


def au(metres: float) -> float:
    return metres / AU_M


def finished(result) -> list:
    return [r for r in result.records if r.status == "finished"]
