"""Typed configuration of one co-simulation run, validated on construction.

Times the user types are milliseconds or seconds; the master works in integer microseconds of simulated time
(the `*_us` properties), so every delay is exact. A bad value raises UserError naming the field, the value and
what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

from cosim.errors import UserError

if TYPE_CHECKING:  # imported lazily: a relay or brain node needs no MuJoCo
    from world import WorldConfig

JITTER_DISTRIBUTIONS = ("uniform", "exponential", "halfnormal")
BRAIN_KINDS = ("fmi3", "fmi2", "c")
NETWORKS = ("nest", "spinnaker")
PROFILES = ("paper", "authors")
INPUT_MODES = ("events", "dc")
# brain settings with a field of their own in BrainConfig, also named as parameters by the SNN hosts
BRAIN_SETTINGS = ("network", "profile", "input_mode", "seed")
TRANSPORTS = ("memq", "udpm")
MODES = ("in-process", "distributed", "realtime")
MAX_DELAY_MS = 1000.0
MAX_STEP_MS = 1000.0
MAX_DURATION_S = 86400.0
STEP_GRID_US = 100  # the SNN's step h: a communication step is a whole number of them


def _fail(name: str, rule: str, value: object) -> None:
    raise UserError(f"{name} must be {rule} (got {value!r})")


def finite_number(value: object) -> bool:
    """A finite int or float; a bool (JSON true) is not a number here, nor an int beyond every float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # JSON's 1 followed by 400 zeros
        return False


def _number(name: str, value: object) -> float:
    if not finite_number(value):
        _fail(name, "a finite number", value)
    return float(value)


def _within(name: str, value: object, lo: float, hi: float, unit: str = "") -> float:
    number = _number(name, value)
    if not lo <= number <= hi:
        _fail(name, f"within {lo:g}..{hi:g}{unit}", value)
    return number


def _choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        _fail(name, f"one of {', '.join(choices)}", value)


def check_seed(name: str, value: object) -> None:
    """A seed of the world, the relay or the network: what an LCM int64 field and the C core's uint64 both hold."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**63:
        _fail(name, "an integer in 0..2^63-1", value)


def ms_to_us(name: str, value_ms: float) -> int:
    """Whole microseconds of a millisecond value; more than three decimals is an error, not a rounding."""
    exact = _number(name, value_ms) * 1000.0
    if not math.isfinite(exact):  # 1e306 ms is a finite number but no count of microseconds
        _fail(name, "a finite number of milliseconds", value_ms)
    us = round(exact)
    # the tolerance only absorbs the binary representation of a decimal (0.1 * 1000 = 100.00000000000001)
    if abs(exact - us) > 1e-9 * max(1.0, abs(exact)):
        _fail(name, "a whole number of microseconds (at most 3 decimals in ms)", value_ms)
    return us


def seconds_to_us(name: str, value_s: float) -> int:
    """Whole microseconds of a positive duration in seconds, at most MAX_DURATION_S."""
    seconds = _number(name, value_s)
    if not 0 < seconds <= MAX_DURATION_S:
        _fail(name, f"within 0..{MAX_DURATION_S:g} s and positive", value_s)
    if round(seconds * 1e6) < 1:
        _fail(name, "at least 1 us", value_s)
    return round(seconds * 1e6)


def positive_seconds(name: str, value_s: float) -> float:
    """A wall-clock duration or interval of a command (no upper bound: a logger may run for days)."""
    if not 0 < _number(name, value_s):
        _fail(name, "a positive number of seconds", value_s)
    return float(value_s)


def default_world() -> WorldConfig:
    """The README's run: the cluttered arena at 10 % obstacle density."""
    from world import WorldConfig

    return WorldConfig(environment="clutter", density=0.10)


@dataclass(frozen=True)
class LinkConfig:
    """One direction of the relay (the robot's Odroid): what it adds to every message passing through.

    delay_ms: fixed delay added to the message time stamp [ms], 0..1000, resolution 1 us.
    jitter_ms: scale of the random extra delay [ms] (0 = none); jitter_distribution names its law:
      uniform on [0, jitter], exponential with mean jitter, halfnormal |N(0, jitter^2)|.
    loss: probability that a message is lost, 0..1.
    bandwidth_eps: link capacity in events per second (None = unlimited); a packet of n events occupies the
      link for n / bandwidth seconds and waits while an earlier packet still occupies it.
    """

    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    jitter_distribution: str = "uniform"
    loss: float = 0.0
    bandwidth_eps: float | None = None

    def check(self, path: str) -> None:
        _within(f"{path}.delay_ms", self.delay_ms, 0.0, MAX_DELAY_MS, " ms")
        ms_to_us(f"{path}.delay_ms", self.delay_ms)
        _within(f"{path}.jitter_ms", self.jitter_ms, 0.0, MAX_DELAY_MS, " ms")
        ms_to_us(f"{path}.jitter_ms", self.jitter_ms)
        _choice(f"{path}.jitter_distribution", self.jitter_distribution, JITTER_DISTRIBUTIONS)
        _within(f"{path}.loss", self.loss, 0.0, 1.0)
        if self.bandwidth_eps is not None and not (_number(f"{path}.bandwidth_eps", self.bandwidth_eps) > 0):
            _fail(f"{path}.bandwidth_eps", "a positive number of events per second, or None", self.bandwidth_eps)

    @property
    def delay_us(self) -> int:
        return ms_to_us("delay_ms", self.delay_ms)

    @property
    def jitter_us(self) -> int:
        return ms_to_us("jitter_ms", self.jitter_ms)


@dataclass(frozen=True)
class RelayConfig:
    """The perception-to-action delay line: the sensor path (EVENTS) and the motor path (MOTOR)."""

    sensor: LinkConfig = field(default_factory=LinkConfig)
    motor: LinkConfig = field(default_factory=LinkConfig)
    seed: int = 0

    def __post_init__(self) -> None:
        self.sensor.check("relay.sensor")
        self.motor.check("relay.motor")
        if self.motor.bandwidth_eps is not None:
            _fail("relay.motor.bandwidth_eps", "None (motor commands carry no events)", self.motor.bandwidth_eps)
        check_seed("relay.seed", self.seed)


@dataclass(frozen=True)
class BrainConfig:
    """Which SNN host runs the network and how the network is configured.

    kind: fmi3 / fmi2 (the built FMU through FMPy) or c (the core library through ctypes).
    parameters: overrides of the core's parameter table by name (e.g. {"tau_fac": 20.0}).
    """

    kind: str = "fmi3"
    network: str = "nest"
    profile: str = "paper"
    input_mode: str = "events"
    seed: int = 0
    parameters: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _choice("brain.kind", self.kind, BRAIN_KINDS)
        _choice("brain.network", self.network, NETWORKS)
        _choice("brain.profile", self.profile, PROFILES)
        _choice("brain.input_mode", self.input_mode, INPUT_MODES)
        check_seed("brain.seed", self.seed)
        if not isinstance(self.parameters, dict):
            _fail("brain.parameters", "an object of parameter names and numbers", self.parameters)
        for name, value in self.parameters.items():
            if name in BRAIN_SETTINGS:  # the brain's own field sets it; a parameter would override it unrecorded
                _fail(f"brain.parameters.{name}", f"left out: {name} is a brain setting (brain.{name}, option "
                                                   f"--{name.replace('_', '-')})", value)
            _number(f"brain.parameters.{name}", value)


@dataclass(frozen=True)
class RunConfig:
    """One closed-loop run: world, relay, brain, clock and transport.

    duration_s: simulated time [s]; the run ends at the first communication point at or after it, or earlier
      when the robot collides or leaves the arena.
    step_ms: communication step [ms], a multiple of 0.1 ms (the SNN step).
    transport: memq (in-process queue) or udpm (LCM multicast, lcm_url or the default loopback URL).
    """

    world: WorldConfig = field(default_factory=lambda: default_world())
    relay: RelayConfig = field(default_factory=RelayConfig)
    brain: BrainConfig = field(default_factory=BrainConfig)
    duration_s: float = 60.0
    step_ms: float = 5.0
    transport: str = "memq"
    lcm_url: str | None = None
    mode: str = "in-process"

    def __post_init__(self) -> None:
        from world import WorldConfig

        if not isinstance(self.world, WorldConfig):
            _fail("world", "a WorldConfig", self.world)
        seconds_to_us("duration_s", self.duration_s)
        step_us = ms_to_us("step_ms", self.step_ms)
        if not (0 < step_us <= MAX_STEP_MS * 1000 and step_us % STEP_GRID_US == 0):
            _fail("step_ms", f"a positive multiple of 0.1 ms up to {MAX_STEP_MS:g} ms", self.step_ms)
        _choice("transport", self.transport, TRANSPORTS)
        if self.lcm_url is not None and self.transport != "udpm":
            _fail("lcm_url", "unset unless transport is udpm", self.lcm_url)
        if self.lcm_url is not None:
            from cosim.lcm_bus import check_url

            check_url(self.lcm_url, "lcm_url")
            if not self.lcm_url.startswith("udpm://"):  # another provider is another transport (file: no replies)
                _fail("lcm_url", "a udpm:// URL for transport udpm", self.lcm_url)
        _choice("mode", self.mode, MODES)

    @property
    def step_us(self) -> int:
        return ms_to_us("step_ms", self.step_ms)

    @property
    def duration_us(self) -> int:
        return seconds_to_us("duration_s", self.duration_s)

    @property
    def steps(self) -> int:
        return -(-self.duration_us // self.step_us)

    def to_dict(self) -> dict[str, Any]:
        """The resolved configuration, JSON-ready."""
        return asdict(self)
