"""The world object the co-simulation master drives: physics, camera frames, measurements."""

from __future__ import annotations

import math
from functools import cached_property
from typing import NamedTuple

import mujoco
import numpy as np

from cosim.errors import UserError
from world.camera import ColumnCamera
from world.config import WorldConfig
from world.density import paper_pixel_density, true_coverage
from world.environments import Layout, build_layout
from world.events import EventCamera, EventFrame
from world.measure import CollisionMonitor
from world.mjcf import build_mjcf
from world.robot import BASES

AU_M = 0.4   # the paper's arbitrary unit


class RobotState(NamedTuple):
    """Ground truth at t_us; fields of gapfinder.robot_state_t plus the measurements (a tuple: made every frame)."""

    t_us: int
    x: float
    y: float
    yaw: float                  # wrapped to (-pi, pi]
    forward_velocity: float     # realised [m/s]
    yaw_rate: float             # realised [rad/s]
    collision: bool             # the analysis square overlaps an element now
    obstacle_id: int            # lowest id of an overlapped element, -1 none
    clearance_centre_m: float   # to the nearest clutter-obstacle centre (nan without obstacles)
    clearance_surface_m: float  # to the nearest obstacle or wall surface
    distance_from_start_m: float

    # the same distances in the paper's unit
    @property
    def clearance_centre_au(self) -> float:
        return self.clearance_centre_m / AU_M

    @property
    def clearance_surface_au(self) -> float:
        return self.clearance_surface_m / AU_M

    @property
    def distance_from_start_au(self) -> float:
        return self.distance_from_start_m / AU_M


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class World:
    """One environment with the robot at its start pose and the event camera; time starts at 0 us, where the
    camera takes its reference image. Stepping, frames and measurements: see docs/world.md."""

    def __init__(self, cfg: WorldConfig) -> None:
        self.cfg = cfg
        layout_seed, model_seed, cap_seed = np.random.SeedSequence(cfg.seed).spawn(3)
        self.layout: Layout = build_layout(cfg, np.random.default_rng(layout_seed))
        # The full document (every element) is the one to view. The physics model leaves out the non-colliding
        # obstacles, which would only cost time in every step; the camera casts its rays against the layout.
        self.mjcf = build_mjcf(self.layout, cfg.camera, cfg.robot)
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(self.layout, cfg.camera, cfg.robot, obstacles=False))
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        mujoco.mj_forward(self.model, self.data)
        self._base = BASES[cfg.robot.model](self.model, self.data, cfg.robot)
        self._base.command(0.0, 0.0)
        self._dt_us = cfg.robot.physics_dt_us
        self._t_us = 0
        self._frame_k = 0
        self._monitor = CollisionMonitor(self.layout, cfg.robot.square_m)
        self.outcome: str | None = None
        self.outcome_t_us: int | None = None
        self.outcome_obstacle_id = -1
        self._camera = ColumnCamera(self.layout, cfg.camera, cfg.shading)
        self._camera.render(*self._base.pose())
        self._events = EventCamera(cfg.camera, self._camera, np.random.default_rng(model_seed),
                                   np.random.default_rng(cap_seed))
        self._judge()

    # --- what a plot needs -------------------------------------------------------------------------
    @property
    def obstacles(self) -> Layout:
        """Every element (clutter obstacles, then walls): centres, half sizes, heights; see world.plot."""
        return self.layout

    @property
    def arena_bounds(self) -> tuple[float, float, float, float]:
        return self.layout.arena_bounds

    @property
    def last_image(self) -> np.ndarray:
        """Luminance image (0..1, row 0 at the top) of the last camera frame, a copy."""
        return self._camera.image.copy()

    @property
    def t_us(self) -> int:
        return self._t_us

    @cached_property
    def density_true(self) -> float:
        """Covered fraction of the 50x50 m clutter arena (exact union area of the footprints)."""
        return true_coverage(self.layout)

    @cached_property
    def density_paper(self) -> float:
        """The authors' JPEG pixel-count measure (the paper's density axis), as a fraction."""
        return paper_pixel_density(self.layout)

    # --- stepping ------------------------------------------------------------------------------------
    def apply_command(self, forward_velocity: float, yaw_rate: float) -> None:
        """Commanded forward velocity [m/s] and yaw rate [rad/s], held until the next call."""
        for name, value in (("forward_velocity", forward_velocity), ("yaw_rate", yaw_rate)):
            if not isinstance(value, (int, float)) or not math.isfinite(value) or abs(value) > 100:
                raise UserError(f"{name} must be a finite number with |value| <= 100 (got {value!r})")
        self._base.command(float(forward_velocity), float(yaw_rate))

    def advance(self, t_end_us: int) -> list[EventFrame]:
        """Simulate up to t_end_us; the event frames of every frame time k*period_us in (t_now, t_end_us]."""
        if not isinstance(t_end_us, (int, np.integer)) or t_end_us < self._t_us:
            raise UserError(f"t_end_us must be an integer >= the current time {self._t_us} (got {t_end_us!r})")
        period = self.cfg.camera.period_us
        frames: list[EventFrame] = []
        while self._t_us < t_end_us:
            next_frame = (self._frame_k + 1) * period
            stop = min(next_frame, int(t_end_us))
            while self._t_us < stop:
                step = min(self._dt_us - self._t_us % self._dt_us, stop - self._t_us)
                self._step(step)
            if self._t_us == next_frame:
                self._frame_k += 1
                self._camera.render(*self._base.pose())
                frames.append(self._events.frame(self._t_us))
        return frames

    def _step(self, step_us: int) -> None:
        self._base.before_step()
        if step_us != self._dt_us:   # a partial step to reach a time off the physics grid
            self.model.opt.timestep = step_us * 1e-6
            mujoco.mj_step(self.model, self.data)
            self.model.opt.timestep = self._dt_us * 1e-6
        else:
            mujoco.mj_step(self.model, self.data)
        self._t_us += step_us
        if self.outcome is None:
            self._judge()

    def _judge(self) -> None:
        x, y, yaw = self._base.pose()
        hit = self._monitor.first_overlap(x, y, yaw)
        xmin, xmax, ymin, ymax = self.layout.arena_bounds
        if hit >= 0:
            self.outcome, self.outcome_t_us, self.outcome_obstacle_id = "collided", self._t_us, hit
        elif not (xmin <= x <= xmax and ymin <= y <= ymax):
            self.outcome, self.outcome_t_us = "left_arena", self._t_us

    # --- measurements ---------------------------------------------------------------------------------
    def state(self) -> RobotState:
        x, y, yaw = self._base.pose()
        v, w = self._base.velocity()
        hit = self._monitor.first_overlap(x, y, yaw)
        centre, surface = self._camera.clearances(x, y)
        x0, y0, _ = self.layout.start
        return RobotState(t_us=self._t_us, x=x, y=y, yaw=_wrap(yaw), forward_velocity=v, yaw_rate=w,
                          collision=hit >= 0, obstacle_id=hit,
                          clearance_centre_m=centre, clearance_surface_m=surface,
                          distance_from_start_m=math.hypot(x - x0, y - y0))
