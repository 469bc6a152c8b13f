"""The SNN hosts behind one interface: the built FMU through FMPy (FMI 3.0 or 2.0), or the core through ctypes.

A brain takes the events whose delivery times fall in one communication interval [t0, t1) and returns the motor
read-out at t1. Events carry absolute delivery times [us]; each brain converts them to what its interface wants
(FMI: time minus the communication point, in [0, step); C: absolute). When an interval holds more events than
the interface can take at once, the interval is split on the SNN's 0.1 ms grid: the network queues events by
their own time stamps, so the split changes nothing but the number of calls.
"""

from __future__ import annotations

import ctypes
import difflib
import shutil
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple, Protocol

import numpy as np
from fmpy.fmi1 import FMICallException

from cosim import fmu_drive, fmu_paths
from cosim.config import BrainConfig, STEP_GRID_US
from cosim.errors import UserError

NETWORK_CODES = {"nest": 0, "spinnaker": 1}
PROFILE_CODES = {"paper": 0, "authors": 1}
INPUT_MODE_CODES = {"events": 0, "dc": 1}
CORE_PROFILES = {"paper": "P", "authors": "A"}
CORE_INPUT_MODES = {"events": "E", "dc": "N"}
FMI2_CAPACITY = 1000  # FMI 2.0 has no arrays: the FMU has 1000 scalar inputs per event field
# FMI 3.0 spike list per 5 ms of step: the densest 5 ms measured fire 11 356 spikes (all populations, reference
# gratings), closed-loop clutter at most 2 740; the FMU takes up to 65536
SPIKE_LIST_PER_5MS, SPIKE_LIST_MAX = 16384, 65536
FMI_WARNING = 1  # fmi2Warning = fmi3Warning: a worse status is a failed call


class BrainOutput(NamedTuple):
    """The SNN's motor read-out at a communication point (a tuple: made every step)."""

    forward_velocity: float  # [m/s]
    yaw_rate: float          # [rad/s], positive = left
    turning: int             # -1 right, 0 none, 1 left
    winner: int              # WTA column, -1 none
    ofi_rate_hz: float


@dataclass
class Events:
    """Events for the brain: pixel, polarity and absolute delivery time [us], sorted by time."""

    x: np.ndarray
    y: np.ndarray
    polarity: np.ndarray
    t_us: np.ndarray

    @property
    def count(self) -> int:
        return len(self.t_us)

    def between(self, lo: int, hi: int) -> "Events":
        a, b = np.searchsorted(self.t_us, [lo, hi], side="left")
        return Events(self.x[a:b], self.y[a:b], self.polarity[a:b], self.t_us[a:b])

    def split(self, t: int) -> tuple["Events", "Events"]:
        """The events before t and those at or after it."""
        i = int(self.t_us.searchsorted(t, side="left"))
        return (Events(self.x[:i], self.y[:i], self.polarity[:i], self.t_us[:i]),
                Events(self.x[i:], self.y[i:], self.polarity[i:], self.t_us[i:]))

    def sorted(self) -> "Events":
        """The same events in time order; equal times keep their order."""
        order = np.argsort(self.t_us, kind="stable")
        return Events(self.x[order], self.y[order], self.polarity[order], self.t_us[order])

    @staticmethod
    def joined(parts: list["Events"]) -> "Events":
        """The events of `parts` one after the other."""
        return Events(np.concatenate([p.x for p in parts]), np.concatenate([p.y for p in parts]),
                      np.concatenate([p.polarity for p in parts]), np.concatenate([p.t_us for p in parts]))


def no_events() -> Events:
    return Events(np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0, np.int64))


class Spikes(NamedTuple):
    """Spikes recorded during one interval: absolute time [us], population index, neuron index."""

    t_us: np.ndarray
    population: np.ndarray
    neuron: np.ndarray


class Brain(Protocol):
    kind: str
    populations: tuple[str, ...]
    parameters: dict[str, float]

    def initial_output(self) -> BrainOutput: ...

    def step(self, t0_us: int, t1_us: int, events: Events) -> BrainOutput: ...

    def spike_counts(self) -> np.ndarray:
        """Spikes per population during the last step (int64, in the order of `populations`)."""
        ...

    def recorded_spikes(self) -> Spikes | None:
        """The spike list of the last step (of the populations asked for by record_only), where the host can
        record it."""
        ...

    def record_only(self, populations: tuple[str, ...]) -> None:
        """From now on, recorded_spikes() lists the spikes of these populations only (at first: of all)."""
        ...

    def close(self) -> None: ...


@lru_cache(maxsize=None)
def network_populations(network: str, profile: str) -> tuple[str, ...]:
    """The populations of a network, in the core's order (the core library knows them; the FMU embeds it)."""
    from cosim.snn import Snn

    with Snn(network, CORE_PROFILES[profile]) as snn:
        return tuple(snn.populations)


@lru_cache(maxsize=None)
def network_sizes(network: str, profile: str) -> dict[str, int]:
    from cosim.snn import Snn

    with Snn(network, CORE_PROFILES[profile]) as snn:
        return dict(snn.sizes)


def _splits(t0: int, t1: int, events: Events, capacity: int) -> list[tuple[int, int, Events]]:
    """[t0, t1) cut on the 0.1 ms grid so that no piece holds more than `capacity` events."""
    if events.count <= capacity:
        return [(t0, t1, events)]
    pieces = []
    start = t0
    while start < t1:
        rest = events.between(start, t1)
        if rest.count <= capacity:
            pieces.append((start, t1, rest))
            break
        # the last grid point not after the first event that does not fit
        end = int(rest.t_us[capacity]) // STEP_GRID_US * STEP_GRID_US
        if end <= start:
            raise RuntimeError(f"more than {capacity} events within 0.1 ms at t = {start} us: over the brain's "
                               f"input capacity")
        piece = rest.between(start, end)
        pieces.append((start, end, piece))
        start = end
    return pieces


def _merge(outputs: list[BrainOutput]) -> BrainOutput:
    """One output for a split interval: the last read-out, with the last winner any piece had."""
    last = outputs[-1]
    if len(outputs) == 1:
        return last
    winner = next((o.winner for o in reversed(outputs) if o.winner >= 0), -1)
    return BrainOutput(last.forward_velocity, last.yaw_rate, last.turning, winner, last.ofi_rate_hz)


# ---------------------------------------------------------------------------------------------------------------
# FMU through FMPy


class FmuBrain:
    """The GapFinderSNN FMU (FMI 3.0 or 2.0), loaded from its .fmu file with FMPy. `spike_list` > 0 (FMI 3.0):
    the FMU lists up to that many spikes per doStep, read into recorded_spikes(); spikes beyond it are counted
    in `spikes_lost`."""

    def __init__(self, config: BrainConfig, capacity: int = 1000, fmu_path: Path | None = None,
                 spike_list: int = 0) -> None:
        import fmpy

        self.kind = config.kind
        self.path = Path(fmu_path) if fmu_path else fmu_paths.fmu_path(config.kind)
        self.description = fmpy.read_model_description(str(self.path))
        self._variables = {v.name: v for v in self.description.modelVariables}
        # the FMU has a spike output for the populations of every network; a run records those of its own
        self.populations = network_populations(config.network, config.profile)
        self._unzipped = fmpy.extract(str(self.path))
        self._stepping = False
        self._fmi3 = config.kind == "fmi3"
        self.spike_list = spike_list if self._fmi3 else 0
        self.spikes_lost = 0
        self._spikes: Spikes | None = None
        self.sizes = network_sizes(config.network, config.profile)
        # an FMI 3.0 doStep takes up to events.capacity events, within the core's queue (parameter event_capacity)
        if "event_capacity" in config.parameters:  # checked here: it sizes the input arrays before _open sets it
            self._parameter("event_capacity", config.parameters["event_capacity"])
        queue = config.parameters.get("event_capacity", self._variables["event_capacity"].start)
        self.capacity = min(capacity, int(float(queue))) if self._fmi3 else FMI2_CAPACITY
        self._messages: list[str] = []  # what the FMU logs while it is set up: why it refuses a configuration
        try:
            self._open(config)
        except FMICallException as err:  # the FMU refused the configuration and logged why
            self.close()
            why = "; ".join(m.partition(": ")[2] for m in self._messages) or str(err)
            raise UserError(f"{self.path.name} refused the brain configuration: {why}") from None
        except BaseException:
            self.close()
            raise

    # -- set-up ---------------------------------------------------------------------------------------------
    def _vr(self, name: str) -> int:
        return self._variables[name].valueReference

    def _open(self, config: BrainConfig) -> None:
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        cls = FMU3Slave if self._fmi3 else FMU2Slave
        self.fmu = cls(guid=self.description.guid, unzipDirectory=self._unzipped,
                       modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName="brain")
        fmu_drive.instantiate_with_log(self.fmu, self._fmi3, self._messages)
        if self._fmi3:
            self.fmu.enterConfigurationMode()
            self.fmu.setUInt64([self._vr("events.capacity"), self._vr("spikes.list_capacity")],
                               [self.capacity, self.spike_list])
            self.fmu.exitConfigurationMode()
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        settings = {"network": NETWORK_CODES[config.network], "profile": PROFILE_CODES[config.profile],
                    "input_mode": INPUT_MODE_CODES[config.input_mode], "seed": config.seed}
        for name, value in {**settings, **config.parameters}.items():
            self._set_start(name, value)
        self.fmu.exitInitializationMode()
        fmu_drive.stop_log(self.fmu, self._messages)  # from here on the FMU's messages are printed
        self._stepping = True
        self.parameters = self._read_parameters()
        self._prepare_io()

    def _parameter(self, name: str, value: float) -> object:
        """The FMU's variable of a parameter the user set, with the value checked against it."""
        variable = self._variables.get(name)
        if variable is None or variable.causality != "parameter":
            known = [n for n, v in self._variables.items() if v.causality == "parameter"]
            close = difflib.get_close_matches(name, known, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else f" ({len(known)} parameters exist)"
            raise UserError(f"brain parameter {name!r} is not a parameter of {self.path.name}{hint}")
        lo, hi = (float(b) if b is not None else None for b in (variable.min, variable.max))
        if (lo is not None and not float(value) >= lo) or (hi is not None and not float(value) <= hi):
            raise UserError(f"brain parameter {name} must be within {variable.min}..{variable.max} (got {value!r})")
        # an int is whole as it is (2^63 - 1 is not a float: comparing through one said it was not an integer)
        if variable.type not in ("Real", "Float64") and not (isinstance(value, int) or float(value).is_integer()):
            raise UserError(f"brain parameter {name} must be an integer (got {value!r})")
        return variable

    def _set_start(self, name: str, value: float) -> None:
        variable = self._parameter(name, value)
        kind = variable.type
        if kind in ("Real", "Float64"):
            (self.fmu.setReal if not self._fmi3 else self.fmu.setFloat64)([variable.valueReference], [float(value)])
            return
        setter = {"Integer": "setInteger", "Int32": "setInt32", "UInt64": "setUInt64"}[kind]
        getattr(self.fmu, setter)([variable.valueReference], [int(value)])

    def _read_parameters(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for name, v in self._variables.items():
            if v.causality != "parameter":
                continue
            getter = {"Real": "getReal", "Float64": "getFloat64", "Integer": "getInteger", "Int32": "getInt32",
                      "UInt64": "getUInt64"}[v.type]
            out[name] = getattr(self.fmu, getter)([v.valueReference])[0]
        return out

    def _prepare_io(self) -> None:
        # Every per-step FMI call goes to the FMU's C function as FMPy loaded it (its argument types set), with
        # value references and value buffers made once and the status checked as FMPy checks it (FMPy's
        # convenience getters build both from Python lists on every call, and its wrappers add a Python layer).
        # The outputs of a doStep come in one call per FMI type: a call costs more than the values it moves.
        fields = ("events.count", "events.x", "events.y", "events.polarity", "events.t_us")
        if self._fmi3:
            # count and the four arrays in one fmi3SetInt32: [count, x[capacity], y[..], polarity[..], t_us[..]]
            self._input_vrs = np.array([self._vr(f) for f in fields], np.uint32)
            self._inputs = np.zeros(1 + 4 * self.capacity, np.int32)
            self._fields = self._inputs[1:].reshape(4, self.capacity)
            self._set_inputs = self._call_with("fmi3SetInt32", self._input_vrs, self._inputs, sized=True)
            self._set_count = self._call_with("fmi3SetInt32", self._input_vrs[:1], self._inputs[:1], sized=True)
        else:
            # FMI 2.0: scalar inputs events.x[1].. ; event by event (x, y, polarity, t_us of event 1, of event 2,
            # ...), so the value references of n events are always the first 4 n of one array
            self._count_vr = np.array([self._vr("events.count")], np.uint32)
            self._count = np.zeros(1, np.int32)
            self._set_count = self._call_with("fmi2SetInteger", self._count_vr, self._count, sized=False)
            self._scalar_vrs = np.array([[self._vr(f"{f}[{i + 1}]") for f in fields[1:]]
                                         for i in range(self.capacity)], np.uint32)
            self._scalars = np.zeros((self.capacity, 4), np.int32)
            self._set_scalars = self._checked(
                "fmi2SetInteger", self.fmu.component,
                self._scalar_vrs.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)))
            self._scalars_p = self._scalars.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))
        counters = tuple(f"spikes.{p}" for p in self.populations)
        listed = self.spike_list
        # FMI 3.0: [forward_velocity, yaw_rate, ofi_rate], [turning, winner, list_t_us[..]],
        # [counters, list_count, list_lost, list_population[..], list_neuron[..]]; FMI 2.0 has no unsigned type,
        # its counters are Integers: [turning, winner, counters]
        reals = ("forward_velocity", "yaw_rate", "ofi_rate")
        ints = ("turning", "winner") + (("spikes.list_t_us",) * bool(listed) if self._fmi3 else counters)
        uints = (counters + ("spikes.list_count", "spikes.list_lost", "spikes.list_population",
                             "spikes.list_neuron") * bool(listed)) if self._fmi3 else ()
        self._reals = np.zeros(3, np.float64)
        self._ints = np.zeros(2 + (listed if self._fmi3 else len(counters)), np.int32)
        self._uints = np.zeros(len(counters) + (2 + 2 * listed if listed else 0), np.uint32)
        get_real, get_int = ("fmi3GetFloat64", "fmi3GetInt32") if self._fmi3 else ("fmi2GetReal", "fmi2GetInteger")
        gets = [(get_real, reals, self._reals), (get_int, ints, self._ints)]
        if self._fmi3:
            gets.append(("fmi3GetUInt32", uints, self._uints))
        self._gets = [self._call_with(f, np.array([self._vr(n) for n in names], np.uint32), buf, sized=self._fmi3)
                      for f, names, buf in gets]
        self._turning_winner = self._ints[:2]
        self._spike_values = self._uints[:len(counters)] if self._fmi3 else self._ints[2:]
        self._counts = np.zeros(len(self.populations), np.int64)
        self._step = self._checked("fmi3DoStep" if self._fmi3 else "fmi2DoStep")
        self._step_refs: list = []
        if self._fmi3:  # the four output flags of fmi3DoStep, passed by reference
            from fmpy.fmi3 import fmi3Boolean, fmi3Float64

            self._step_flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()]
            self._step_refs = [ctypes.byref(flag) for flag in self._step_flags]
        if listed:
            head = len(counters)
            self._list_head = self._uints[head:head + 2]  # count, lost
            self._list_ids = self._uints[head + 2:].reshape(2, listed)  # population, neuron
            self._list_t = self._ints[2:]
            # the list numbers a population p by its counter spikes.<population>, value reference 100 + p
            counters_by_vr = sorted((v.valueReference, v.name[len("spikes."):]) for v in self._variables.values()
                                    if v.name.startswith("spikes.") and not v.name.startswith("spikes.list_"))
            self._list_population = np.array([self.populations.index(name) if name in self.populations else -1
                                              for _, name in counters_by_vr], np.int32)
            self._list_neuron = self._list_ids[1].view(np.int32)  # the values astype(np.int32) would give
            self.record_only(self.populations)

    def record_only(self, populations: tuple[str, ...]) -> None:
        if self.spike_list:  # listed or not, by the FMU's population number
            self._listed = np.array([p in populations for p in self.populations], bool)[self._list_population]

    def _checked(self, name: str, *fixed: object):
        """The FMU's FMI function `name` as FMPy loaded it (ctypes, argument types set), called with the `fixed`
        arguments first; a status worse than a warning raises FMICallException as FMPy's wrappers do."""
        function = getattr(self.fmu.dll, name)

        def call(*args: object) -> None:
            status = function(*fixed, *args)
            if status > FMI_WARNING:
                raise FMICallException(function=name, status=status)

        return call

    def _call_with(self, name: str, vrs: np.ndarray, values: np.ndarray, sized: bool):
        """name(component, vrs, nvr, values[, nValues]) with the buffers' pointers taken once (`sized`: the
        FMI 3.0 signature, which also passes the number of values). The buffers must stay allocated."""
        ctype = np.ctypeslib.as_ctypes_type(values.dtype)
        args = [self.fmu.component, vrs.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)), len(vrs),
                values.ctypes.data_as(ctypes.POINTER(ctype))] + ([values.size] if sized else [])
        return self._checked(name, *args)

    # -- stepping -------------------------------------------------------------------------------------------
    def _push(self, t0: int, events: Events) -> None:
        n = events.count
        if self._fmi3:
            self._inputs[0] = n
            if n == 0:
                self._set_count()
                return
            f = self._fields
            f[0, :n], f[1, :n], f[2, :n] = events.x, events.y, events.polarity
            np.subtract(events.t_us, t0, out=f[3, :n], casting="unsafe")  # in [0, step): fits int32
            self._set_inputs()
            return
        self._count[0] = n
        self._set_count()
        if n:
            v = self._scalars
            v[:n, 0], v[:n, 1], v[:n, 2] = events.x, events.y, events.polarity
            np.subtract(events.t_us, t0, out=v[:n, 3], casting="unsafe")
            self._set_scalars(4 * n, self._scalars_p)

    def _do_step(self, a_us: int, b_us: int) -> None:
        self._step(self.fmu.component, a_us / 1e6, (b_us - a_us) / 1e6, True, *self._step_refs)

    def _read(self) -> BrainOutput:
        """All outputs into their buffers; the motor read-out."""
        for get in self._gets:
            get()
        v, w, ofi = self._reals.tolist()
        turning, winner = self._turning_winner.tolist()
        return BrainOutput(v, w, turning, winner, ofi)

    def initial_output(self) -> BrainOutput:
        return self._read()

    def step(self, t0_us: int, t1_us: int, events: Events) -> BrainOutput:
        outputs, counts, listed = [], [], []
        try:
            for a, b, piece in _splits(t0_us, t1_us, events, self.capacity):
                self._push(a, piece)
                self._do_step(a, b)
                outputs.append(self._read())
                counts.append(self._spike_values.astype(np.int64))
                if self.spike_list:
                    listed.append(self._read_list(a))
        except FMICallException as err:  # the FMU logged why; the run stops with one line naming the call
            raise RuntimeError(f"{self.path.name} at t = {t0_us} us: {err}") from None
        self._counts = counts[0] if len(counts) == 1 else np.sum(counts, axis=0)
        if self.spike_list:
            self._spikes = Spikes(*listed[0]) if len(listed) == 1 else Spikes(*map(np.concatenate, zip(*listed)))
        return _merge(outputs)

    def _read_list(self, t0_us: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The listed spikes of the last doStep (which started at t0_us), of the populations recorded: absolute
        time, population, neuron (copies)."""
        n, lost = self._list_head.tolist()
        self.spikes_lost += lost
        fmu_population = self._list_ids[0, :n]
        kept = self._listed.take(fmu_population).nonzero()[0]
        return (self._list_t.take(kept) + np.int64(t0_us), self._list_population.take(fmu_population.take(kept)),
                self._list_neuron.take(kept))

    def spike_counts(self) -> np.ndarray:
        return self._counts  # a new array every step

    def recorded_spikes(self) -> Spikes | None:
        return self._spikes

    def close(self) -> None:
        fmu = getattr(self, "fmu", None)
        if fmu is not None:
            fmu_drive.stop_log(fmu, self._messages)
        if fmu is not None and getattr(fmu, "component", None):
            try:
                if self._stepping:  # fmiTerminate is only allowed once initialisation has finished
                    fmu.terminate()
            finally:
                fmu.freeInstance()
                fmu.component = None
        shutil.rmtree(self._unzipped, ignore_errors=True)


# ---------------------------------------------------------------------------------------------------------------
# The C core through ctypes

RECORD_CHUNK_US = 5000  # the spike record is emptied at least this often, which bounds its size


class CoreBrain:
    """The SNN core library (cosim.snn) driven directly: absolute event times, spike record of every step."""

    kind = "c"

    def __init__(self, config: BrainConfig, capacity: int = 1000) -> None:
        from cosim.snn import EVENT_DTYPE, Snn

        self.snn = Snn(config.network, CORE_PROFILES[config.profile], CORE_INPUT_MODES[config.input_mode],
                       config.seed, **config.parameters)
        self.populations = tuple(self.snn.populations)
        self.sizes = dict(self.snn.sizes)
        self.parameters = dict(config.parameters)
        self.capacity = min(capacity, self.snn.event_capacity)
        self.snn.record(self.snn.neuron_count * (RECORD_CHUNK_US // STEP_GRID_US))
        self._batch = np.empty(self.capacity, EVENT_DTYPE)  # the events of one push, in the core's layout
        self._counts = np.zeros(len(self.populations), np.int64)
        self._spikes: Spikes | None = None
        self._listed: np.ndarray | None = None  # per population (None: all)

    def record_only(self, populations: tuple[str, ...]) -> None:
        self._listed = np.array([p in populations for p in self.populations], bool)

    def initial_output(self) -> BrainOutput:
        return self._read()

    def _read(self) -> BrainOutput:
        o = self.snn.outputs()
        return BrainOutput(o.forward_velocity, o.yaw_rate, int(o.turning), int(o.winner), o.ofi_rate_hz)

    def step(self, t0_us: int, t1_us: int, events: Events) -> BrainOutput:
        outputs, recorded, counts = [], [], []
        for a, b, piece in _splits(t0_us, t1_us, events, self.capacity):
            if piece.count:
                batch = self._batch[:piece.count]
                batch["x"], batch["y"], batch["polarity"], batch["t_us"] = piece.x, piece.y, piece.polarity, piece.t_us
                self.snn.push_events(batch)
            t = a
            while t < b:  # in chunks, so the spike record never overflows
                t = min(t + RECORD_CHUNK_US, b)
                self.snn.advance(t)
                counts.append(self.snn.spike_count_array().astype(np.int64))
                recorded.append(self.snn.recorded())
            outputs.append(self._read())
        self._counts = counts[0] if len(counts) == 1 else np.sum(counts, axis=0)
        spikes = recorded[0] if len(recorded) == 1 else np.concatenate(recorded)  # each one a copy of the record
        if self._listed is not None:
            spikes = spikes[self._listed[spikes["population"]]]
        self._spikes = Spikes(spikes["t_us"], spikes["population"], spikes["neuron"])  # int64, int32, int32
        return _merge(outputs)

    def spike_counts(self) -> np.ndarray:
        return self._counts  # a new array every step

    def recorded_spikes(self) -> Spikes | None:
        return self._spikes

    def close(self) -> None:
        self.snn.close()


def open_brain(config: BrainConfig, step_us: int, frame_us: int, events_per_frame: int) -> Brain:
    """The brain of `config`. The FMU's input arrays hold one camera frame (every doStep passes all their
    elements, so larger arrays cost time even when nearly empty); a step with more events is split. The core
    queues events itself: its capacity covers the frames that can fall in one step."""
    if config.kind in fmu_paths.FMU_FILES:  # FMI 3.0 lists the spikes of each step for the raster
        spike_list = min(SPIKE_LIST_MAX, SPIKE_LIST_PER_5MS * -(-step_us // 5000))
        return FmuBrain(config, capacity=events_per_frame, spike_list=spike_list)
    return CoreBrain(config, capacity=events_per_frame * (-(-step_us // frame_us) + 1))
