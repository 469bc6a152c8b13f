"""Typed configuration of the world: camera, robot, scene shading, environment. Validated on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cosim.config import check_seed, finite_number
from cosim.errors import UserError

ENVIRONMENTS = ("clutter", "gaps", "corridor", "narrowing", "box", "robot_corridor")
CAMERA_MODELS = ("nrp", "dvs")
SENSOR_ROLLS_DEG = (0, 90)
ROBOT_MODELS = ("kinematic", "physical")
# Plant gains (k_v, k_w): realised = gain * commanded (model-spec 4.4).
PLANT_GAINS = {"nominal": (1.0, 1.0), "nrp": (0.354, 0.843)}
DENSITY_MEASURES = ("paper", "true")
CLEAR_ZONES = ("square", "circle2m")
OBSTACLE_TEXTURES = ("grating", "checkerboard")
GAP_ARENAS = ("large", "small")
BOX_SIZES = ("small", "big")
DENSITY_MAX = {"paper": 0.45, "true": 0.60}  # clutter density limits per measure (fraction)
GAP_WIDTH_M = (0.5, 6.5)       # limits of the gaps environment's variable gap
CORRIDOR_WIDTH_M = (0.6, 20)   # limits of the corridor's centre-line width
MAX_PIXELS = 1 << 22
MAX_SUBCOLUMNS = 64


def _require(ok: bool, name: str, rule: str, value: object) -> None:
    if not ok:
        raise UserError(f"{name} must be {rule} (got {value!r})")


def _positive(name: str, value: float) -> None:
    _require(finite_number(value) and value > 0, name, "a positive number", value)


def _choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    _require(value in choices, name, f"one of {', '.join(choices)}", value)


@dataclass(frozen=True)
class CameraConfig:
    """Event camera: geometry, frame rate, cap and the event model."""

    width: int = 128
    height: int = 40
    hfov_deg: float = 140.0          # pinhole; vertical FOV follows from square pixels (81.3 deg at 128x40)
    period_us: int = 5000            # 200 Hz
    cap: int = 1000                  # events kept per frame (uniform random subset, seeded)
    far_m: float = 5.0               # far clip plane (depth along the optical axis), as in the Gazebo model
    mount_forward_m: float = 0.15    # ahead of the robot reference point
    mount_height_m: float = 0.25
    subcolumns: int = 1              # rays per pixel column; >1 also anti-aliases silhouettes
    # sensor mounted a quarter turn about the optical axis (square sensors only): events in sensor coordinates,
    # x = height - 1 - image row, y = image column (0 = left), so the sensor's y axis runs left to right
    sensor_roll_deg: int = 0
    model: str = "nrp"
    # "nrp": linear 8-bit grey frame difference (model-spec 6.1)
    threshold_grey: int = 10
    # "dvs": log intensity, per-pixel reference, interpolated sub-frame time stamps (ESIM / v2e style)
    contrast_on: float = 0.5
    contrast_off: float = 0.5
    log_eps: float = 0.05
    threshold_mismatch: float = 0.0  # s.d. of the per-pixel threshold, relative, fixed at start from the seed
    noise_rate_hz: float = 0.0       # background (shot) events per pixel per second, random polarity

    def __post_init__(self) -> None:
        for name in ("width", "height", "period_us", "cap", "subcolumns", "threshold_grey"):
            value = getattr(self, name)
            _require(isinstance(value, int) and not isinstance(value, bool) and value > 0,
                     f"camera.{name}", "a positive integer", value)
        _require(self.width <= 32767 and self.height <= 32767, "camera.width/height", "<= 32767", (self.width, self.height))
        # the images and reference buffers are width x height doubles: 4 Mpixel is 32 MB each
        _require(self.width * self.height <= MAX_PIXELS, "camera.width*height", f"at most {MAX_PIXELS} pixels",
                 self.width * self.height)
        _require(self.subcolumns <= MAX_SUBCOLUMNS, "camera.subcolumns", f"at most {MAX_SUBCOLUMNS}", self.subcolumns)
        _require(self.threshold_grey <= 255, "camera.threshold_grey", "at most 255 (8-bit grey levels)",
                 self.threshold_grey)
        _require(finite_number(self.hfov_deg) and 0 < self.hfov_deg < 179, "camera.hfov_deg",
                 "in (0, 179)", self.hfov_deg)
        for name in ("far_m", "mount_height_m", "contrast_on", "contrast_off", "log_eps"):
            _positive(f"camera.{name}", getattr(self, name))
        _require(finite_number(self.mount_forward_m),
                 "camera.mount_forward_m", "a finite number", self.mount_forward_m)
        _require(finite_number(self.threshold_mismatch) and 0 <= self.threshold_mismatch < 0.5,
                 "camera.threshold_mismatch", "in [0, 0.5)", self.threshold_mismatch)
        _require(finite_number(self.noise_rate_hz) and 0 <= self.noise_rate_hz <= 1e4,
                 "camera.noise_rate_hz", "in [0, 10000]", self.noise_rate_hz)
        _choice("camera.model", self.model, CAMERA_MODELS)
        _require(self.sensor_roll_deg in SENSOR_ROLLS_DEG and not isinstance(self.sensor_roll_deg, bool),
                 "camera.sensor_roll_deg", "0 or 90", self.sensor_roll_deg)
        _require(self.sensor_roll_deg == 0 or self.width == self.height, "camera.sensor_roll_deg",
                 f"0 unless width == height (width {self.width}, height {self.height})", self.sensor_roll_deg)

    @property
    def focal_px(self) -> float:
        return (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2 * math.atan((self.height / 2) / self.focal_px))


@dataclass(frozen=True)
class RobotConfig:
    """The robot base and its plant gains."""

    model: str = "kinematic"         # "kinematic": planar base, exact; "physical": two driven wheels and casters
    gains: str = "nominal"           # plant gains preset, see PLANT_GAINS
    physics_dt_us: int = 1000        # MuJoCo time step (Gazebo used 1 ms)
    square_m: float = 0.40           # side of the analysis square used for collisions

    def __post_init__(self) -> None:
        _choice("robot.model", self.model, ROBOT_MODELS)
        _choice("robot.gains", self.gains, tuple(PLANT_GAINS))
        _require(isinstance(self.physics_dt_us, int) and 50 <= self.physics_dt_us <= 5000,
                 "robot.physics_dt_us", "an integer in [50, 5000]", self.physics_dt_us)
        _positive("robot.square_m", self.square_m)

    @property
    def gain_v(self) -> float:
        return PLANT_GAINS[self.gains][0]

    @property
    def gain_w(self) -> float:
        return PLANT_GAINS[self.gains][1]


@dataclass(frozen=True)
class ShadingConfig:
    """Luminance of the scene (0..1): Lambert faces under the Gazebo worlds' light, plain floor and sky."""

    stripe_black: float = 0.0
    stripe_white: float = 1.0
    black_fraction: float = 0.559    # of each grating period (the authors' texture)
    floor_albedo: float = 0.7
    sky: float = 0.7
    ambient: float = 0.4
    diffuse: float = 0.5
    light_direction: tuple[float, float, float] = (0.1, 0.1, -0.9)

    def __post_init__(self) -> None:
        for name in ("stripe_black", "stripe_white", "floor_albedo", "sky", "ambient", "diffuse"):
            value = getattr(self, name)
            _require(finite_number(value) and 0 <= value <= 1, f"shading.{name}", "in [0, 1]", value)
        _require(finite_number(self.black_fraction) and 0 < self.black_fraction < 1,
                 "shading.black_fraction", "in (0, 1)", self.black_fraction)
        light = self.light_direction
        _require(isinstance(light, (tuple, list)) and len(light) == 3
                 and all(finite_number(v) for v in light) and light[2] < 0,
                 "shading.light_direction", "three finite numbers pointing down (z < 0)", light)


@dataclass(frozen=True)
class WorldConfig:
    """Everything that defines one world. Lengths in metres. Parameters of other environments are ignored."""

    environment: str = "clutter"
    seed: int = 0
    # clutter: give obstacle_count, or density (fraction, in density_measure units), or neither (N ~ U{1..499})
    obstacle_count: int | None = None
    density: float | None = None
    density_measure: str = "paper"   # "paper": the authors' JPEG pixel count; "true": covered area fraction
    clear_zone: str = "square"       # "square": centres outside |x|,|y| <= 2 m; "circle2m": footprints >= 2 m away
    obstacle_grating_m: float = 1.0 / 18   # 18 periods per 1 m face (environments-spec 1.4)
    obstacle_texture: str = "grating"      # or "checkerboard": square cells of half obstacle_grating_m
    wall_grating_m: float = 2.0 / 18       # 18 periods per 2 m wall element
    # gaps
    gap_arena: str = "large"
    gap_width_m: float = 4.0
    # corridor (centre-line width)
    corridor_width_m: float = 6.0
    # box
    box_size: str = "small"
    # start pose override (x, y, yaw); None = the environment's start pose
    start: tuple[float, float, float] | None = None
    camera: CameraConfig = field(default_factory=CameraConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    shading: ShadingConfig = field(default_factory=ShadingConfig)

    def __post_init__(self) -> None:
        for name, kind in (("camera", CameraConfig), ("robot", RobotConfig), ("shading", ShadingConfig)):
            _require(isinstance(getattr(self, name), kind), name, f"a {kind.__name__}", getattr(self, name))
        _choice("environment", self.environment, ENVIRONMENTS)
        check_seed("seed", self.seed)
        if self.obstacle_count is not None:
            _require(isinstance(self.obstacle_count, int) and not isinstance(self.obstacle_count, bool)
                     and 0 <= self.obstacle_count <= 20000,
                     "obstacle_count", "an integer in [0, 20000]", self.obstacle_count)
            _require(self.density is None, "density", "None when obstacle_count is given", self.density)
        if self.density is not None:
            top = DENSITY_MAX["paper" if self.density_measure == "paper" else "true"]
            _require(finite_number(self.density) and 0 <= self.density <= top,
                     "density", f"a fraction in [0, {top}] ({self.density_measure} measure)", self.density)
        _choice("density_measure", self.density_measure, DENSITY_MEASURES)
        _choice("clear_zone", self.clear_zone, CLEAR_ZONES)
        _positive("obstacle_grating_m", self.obstacle_grating_m)
        _choice("obstacle_texture", self.obstacle_texture, OBSTACLE_TEXTURES)
        _positive("wall_grating_m", self.wall_grating_m)
        _choice("gap_arena", self.gap_arena, GAP_ARENAS)
        lo, hi = GAP_WIDTH_M
        _require(finite_number(self.gap_width_m) and lo <= self.gap_width_m <= hi,
                 "gap_width_m", f"in [{lo}, {hi}]", self.gap_width_m)
        lo, hi = CORRIDOR_WIDTH_M
        _require(finite_number(self.corridor_width_m) and lo <= self.corridor_width_m <= hi,
                 "corridor_width_m", f"in [{lo}, {hi}]", self.corridor_width_m)
        _choice("box_size", self.box_size, BOX_SIZES)
        if self.start is not None:
            start = self.start
            _require(isinstance(start, (tuple, list)) and len(start) == 3 and all(finite_number(v) for v in start),
                     "start", "three finite numbers (x, y, yaw)", start)
        _require(self.camera.period_us % self.robot.physics_dt_us == 0, "camera.period_us",
                 f"a multiple of robot.physics_dt_us={self.robot.physics_dt_us}", self.camera.period_us)
