"""The two robot bases: how a (forward velocity, yaw rate) command becomes actuator controls, and what the
pose and the realised velocities are. Plant gains scale the command first (model-spec 4.4)."""

from __future__ import annotations

import math

import mujoco

from world.config import RobotConfig
from world.mjcf import WHEEL_RADIUS_M, WHEEL_TRACK_M


class KinematicBase:
    """Planar slide-slide-hinge base whose velocities are prescribed before every step: the body-frame command
    rotated by the current heading. Where the body touches a wall, the part of that motion (translation and
    rotation) that would push a contact point into the wall is taken out first, by a mass-weighted projection
    per contact (a few Gauss-Seidel sweeps), so the robot slides and turns along walls; the soft contact then
    pushes it out of its small remaining penetration."""

    SWEEPS = 3

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, cfg: RobotConfig) -> None:
        self._d, self._kv, self._kw = data, cfg.gain_v, cfg.gain_w
        self._qpos, self._qvel = data.qpos, data.qvel   # views into MjData, looked up once (called every step)
        self._v = self._w = 0.0
        self._chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "chassis")
        body = model.geom_bodyid[self._chassis]
        self._inv_mass = 1.0 / model.body_mass[body]
        self._inv_inertia = 1.0 / model.body_inertia[body][2]

    def command(self, forward_velocity: float, yaw_rate: float) -> None:
        self._v, self._w = self._kv * forward_velocity, self._kw * yaw_rate

    def before_step(self) -> None:
        d, q = self._d, self._qpos
        yaw = q[2]
        vx, vy, w = self._v * math.cos(yaw), self._v * math.sin(yaw), self._w
        n = d.ncon
        contacts = [d.contact[i] for i in range(n)] if n else ()
        for _ in range(self.SWEEPS if n else 0):
            for contact in contacts:
                # the normal points from geom1 to geom2; turn it to point from the robot into the wall
                sign = -1.0 if contact.geom2 == self._chassis else 1.0
                nx, ny = sign * contact.frame[0], sign * contact.frame[1]
                rx, ry = contact.pos[0] - q[0], contact.pos[1] - q[1]
                arm = rx * ny - ry * nx                      # yaw rate -> normal speed of the contact point
                into = vx * nx + vy * ny + w * arm
                if into > 0:
                    scale = into / (self._inv_mass + self._inv_inertia * arm * arm)
                    vx -= scale * self._inv_mass * nx
                    vy -= scale * self._inv_mass * ny
                    w -= scale * self._inv_inertia * arm
        qvel = self._qvel
        qvel[0], qvel[1], qvel[2] = vx, vy, w

    def pose(self) -> tuple[float, float, float]:
        q = self._qpos
        return float(q[0]), float(q[1]), float(q[2])

    def velocity(self) -> tuple[float, float]:
        q, v = self._qpos, self._qvel
        return float(v[0] * math.cos(q[2]) + v[1] * math.sin(q[2])), float(v[2])


class WheeledBase:
    """Free-floating chassis on two driven wheels (velocity servos on the wheel hinges) and two casters."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, cfg: RobotConfig) -> None:
        self._d, self._kv, self._kw = data, cfg.gain_v, cfg.gain_w

    def command(self, forward_velocity: float, yaw_rate: float) -> None:
        v, w = self._kv * forward_velocity, self._kw * yaw_rate
        self._d.ctrl[0] = (v - w * WHEEL_TRACK_M / 2) / WHEEL_RADIUS_M   # left
        self._d.ctrl[1] = (v + w * WHEEL_TRACK_M / 2) / WHEEL_RADIUS_M   # right

    def before_step(self) -> None:
        """The wheel servos hold their targets; nothing to do per step."""

    def _yaw(self) -> float:
        qw, qx, qy, qz = self._d.qpos[3:7]
        return math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))

    def pose(self) -> tuple[float, float, float]:
        q = self._d.qpos
        return float(q[0]), float(q[1]), self._yaw()

    def velocity(self) -> tuple[float, float]:
        v, yaw = self._d.qvel, self._yaw()
        # free joint: linear velocity in the world frame, angular velocity in the body frame
        return float(v[0] * math.cos(yaw) + v[1] * math.sin(yaw)), float(v[5])


# A test drive (forward velocity [m/s], yaw rate [rad/s], duration [us]): 1 m/s intersaccades and 4 rad/s
# saccades, as the SNN commands them (model-spec 4.1). Used to compare the two bases.
MANOEUVRE = ((1.0, 0.0, 1_000_000), (0.15, 4.0, 400_000), (1.0, 0.0, 800_000), (0.15, -4.0, 300_000),
             (0.6, 0.0, 1_500_000))

BASES = {"kinematic": KinematicBase, "physical": WheeledBase}
