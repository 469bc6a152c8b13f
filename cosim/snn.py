"""ctypes binding of the SNN shared library (build/controller_c/libgapfinder_snn.so).

`Snn` owns one model and one data instance: configure by parameter name, push camera events as a numpy
structured array, advance, read outputs, spike counts, recorded spikes and the state image.
"""

from __future__ import annotations

import ctypes as C
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from cosim import paths
from cosim.errors import UserError

NETWORKS = {"nest": 0, "spinnaker": 1}
PROFILES = {"P": 0, "A": 1}
INPUT_MODES = {"E": 0, "N": 1}
STEP_US = 100
MSG_LEN = 256
MAX_PARAMS = 128

STATUS = {0: "ok", 1: "parameter", 2: "event", 3: "time", 4: "size", 5: "memory", 6: "argument"}

EVENT_DTYPE = np.dtype([("x", "<i4"), ("y", "<i4"), ("polarity", "<i4"), ("t_us", "<i8")], align=True)
SPIKE_DTYPE = np.dtype([("t_us", "<i8"), ("population", "<i4"), ("neuron", "<i4")], align=True)


class SnnError(UserError):
    """A call of the library failed; the message names the field and the value."""

    def __init__(self, status: int, message: str):
        super().__init__(message or f"SNN call failed ({STATUS.get(status, status)})")
        self.status = status


class _ParamInfo(C.Structure):
    _fields_ = [("name", C.c_char_p), ("unit", C.c_char_p), ("min", C.c_double), ("max", C.c_double),
                ("is_integer", C.c_int), ("description", C.c_char_p)]


class _Config(C.Structure):
    _fields_ = [("network", C.c_int), ("profile", C.c_int), ("input_mode", C.c_int), ("seed", C.c_uint64),
                ("value", C.c_double * MAX_PARAMS)]


class _NeuronState(C.Structure):
    _fields_ = [("v_m", C.c_double), ("i_ex", C.c_double), ("i_in", C.c_double), ("gain", C.c_double),
                ("refractory_steps", C.c_int32)]


class _Outputs(C.Structure):
    _fields_ = [("forward_velocity", C.c_double), ("yaw_rate", C.c_double), ("turning", C.c_int),
                ("winner", C.c_int32), ("ofi_rate_hz", C.c_double)]


@dataclass(frozen=True)
class Param:
    name: str
    unit: str
    min: float
    max: float
    is_integer: bool
    description: str


@dataclass(frozen=True)
class Outputs:
    forward_velocity: float
    yaw_rate: float
    turning: int
    winner: int
    ofi_rate_hz: float


def library_path() -> Path:
    return paths.built("controller_c/libgapfinder_snn.so")


@lru_cache(maxsize=None)
def lib(path: str | None = None) -> C.CDLL:
    so = C.CDLL(str(path or library_path()))
    P, D, M = C.c_void_p, C.c_double, C.c_char_p
    sigs = {
        "gf_param_count": (C.c_int, []),
        "gf_param": (C.POINTER(_ParamInfo), [C.c_int]),
        "gf_param_index": (C.c_int, [M]),
        "gf_config_init": (C.c_int, [C.POINTER(_Config), C.c_int, C.c_int]),
        "gf_config_set": (C.c_int, [C.POINTER(_Config), M, D, M, C.c_size_t]),
        "gf_config_validate": (C.c_int, [C.POINTER(_Config), M, C.c_size_t]),
        "gf_model_create": (C.c_int, [C.POINTER(_Config), C.POINTER(P), M, C.c_size_t]),
        "gf_model_free": (None, [P]),
        "gf_data_create": (C.c_int, [P, C.POINTER(P)]),
        "gf_data_free": (None, [P]),
        "gf_reset": (None, [P, P]),
        "gf_push_events": (C.c_int, [P, P, P, C.c_size_t, M, C.c_size_t]),
        "gf_event_capacity": (C.c_size_t, [P]),
        "gf_advance": (C.c_int, [P, P, C.c_int64]),
        "gf_time_us": (C.c_int64, [P]),
        "gf_get_outputs": (None, [P, P, C.POINTER(_Outputs)]),
        "gf_population_count": (C.c_int, [P]),
        "gf_population_name": (M, [P, C.c_int]),
        "gf_population_size": (C.c_int, [P, C.c_int]),
        "gf_spike_counts": (None, [P, P, P]),
        "gf_record_spikes": (None, [P, P, C.c_size_t]),
        "gf_recorded_spikes": (C.c_size_t, [P, C.POINTER(C.c_size_t)]),
        "gf_clear_spike_record": (None, [P]),
        "gf_inject_spike": (C.c_int, [P, P, C.c_int, C.c_int, C.c_int, D, C.c_int64, M, C.c_size_t]),
        "gf_set_current": (C.c_int, [P, P, C.c_int, C.c_int, D]),
        "gf_neuron": (C.c_int, [P, P, C.c_int, C.c_int, C.POINTER(_NeuronState)]),
        "gf_neuron_count": (C.c_int, [P]),
        "gf_synapse_count": (C.c_long, [P]),
        "gf_state_size": (C.c_size_t, [P]),
        "gf_state_save": (C.c_int, [P, P, P, C.c_size_t]),
        "gf_state_load": (C.c_int, [P, P, P, C.c_size_t, M, C.c_size_t]),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(so, name)
        fn.restype, fn.argtypes = res, args
    return so


def parameters() -> list[Param]:
    so = lib()
    out = []
    for i in range(so.gf_param_count()):
        p = so.gf_param(i).contents
        out.append(Param(p.name.decode(), p.unit.decode(), p.min, p.max, bool(p.is_integer),
                         p.description.decode()))
    return out


def _check(status: int, msg: C.Array | None = None) -> None:
    if status != 0:
        raise SnnError(status, msg.value.decode() if msg is not None else "")


class Snn:
    """One SNN instance: network 'nest' | 'spinnaker', profile 'P' | 'A', input mode 'E' | 'N'."""

    # what close() frees; unset until __init__ gets that far (a refused configuration leaves nothing to free)
    _model: C.c_void_p | None = None
    _data: C.c_void_p | None = None

    def __init__(self, network: str = "nest", profile: str = "P", input_mode: str = "E", seed: int = 1,
                 **params: float):
        if network not in NETWORKS:
            raise UserError(f"network must be one of {', '.join(NETWORKS)} (got {network!r})")
        if profile not in PROFILES:
            raise UserError(f"profile must be one of {', '.join(PROFILES)} (got {profile!r})")
        if input_mode not in INPUT_MODES:
            raise UserError(f"input_mode must be one of {', '.join(INPUT_MODES)} (got {input_mode!r})")
        self._lib = so = lib()
        self._model = C.c_void_p()
        self._data = C.c_void_p()
        cfg = _Config()
        _check(so.gf_config_init(C.byref(cfg), NETWORKS[network], PROFILES[profile]))
        cfg.input_mode = INPUT_MODES[input_mode]
        cfg.seed = seed
        msg = C.create_string_buffer(MSG_LEN)
        for name, value in params.items():
            _check(so.gf_config_set(C.byref(cfg), name.encode(), float(value), msg, MSG_LEN), msg)
        _check(so.gf_model_create(C.byref(cfg), C.byref(self._model), msg, MSG_LEN), msg)
        _check(so.gf_data_create(self._model, C.byref(self._data)))
        self.network, self.profile, self.input_mode, self.seed = network, profile, input_mode, seed
        self.populations = [so.gf_population_name(self._model, i).decode()
                            for i in range(so.gf_population_count(self._model))]
        self.sizes = {n: so.gf_population_size(self._model, i) for i, n in enumerate(self.populations)}
        self._record: np.ndarray | None = None

    def close(self) -> None:
        if self._data:
            self._lib.gf_data_free(self._data)
            self._data = C.c_void_p()
        if self._model:
            self._lib.gf_model_free(self._model)
            self._model = C.c_void_p()

    def __enter__(self) -> "Snn":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    # ---- stepping -----------------------------------------------------------------------------
    @property
    def time_us(self) -> int:
        return self._lib.gf_time_us(self._data)

    @property
    def neuron_count(self) -> int:
        return self._lib.gf_neuron_count(self._model)

    @property
    def synapse_count(self) -> int:
        return self._lib.gf_synapse_count(self._model)

    @property
    def event_capacity(self) -> int:
        return self._lib.gf_event_capacity(self._model)

    def reset(self) -> None:
        self._lib.gf_reset(self._model, self._data)

    def push_events(self, events: np.ndarray) -> None:
        ev = np.ascontiguousarray(events, dtype=EVENT_DTYPE)
        msg = C.create_string_buffer(MSG_LEN)
        _check(self._lib.gf_push_events(self._model, self._data, ev.ctypes.data, len(ev), msg, MSG_LEN), msg)

    def advance(self, t_us: int) -> None:
        status = self._lib.gf_advance(self._model, self._data, int(t_us))
        if status != 0:
            raise SnnError(status, f"t_us must be >= the current time {self.time_us} us (got {t_us})")

    def outputs(self) -> Outputs:
        out = _Outputs()
        self._lib.gf_get_outputs(self._model, self._data, C.byref(out))
        return Outputs(out.forward_velocity, out.yaw_rate, out.turning, out.winner, out.ofi_rate_hz)

    def spike_counts(self) -> dict[str, int]:
        return dict(zip(self.populations, self.spike_count_array().tolist()))

    def spike_count_array(self) -> np.ndarray:
        """Spikes of every population in the last advance, in the order of `populations` (a new array)."""
        counts = np.zeros(len(self.populations), dtype=np.uint32)
        self._lib.gf_spike_counts(self._model, self._data, counts.ctypes.data)
        return counts

    # ---- probing ------------------------------------------------------------------------------
    def inject(self, population: str, neuron: int, weight: float, t_us: int, channel: int | None = None) -> None:
        """One input spike (pA) into a neuron; TDE populations: channel 0 = trigger, 1 = facilitator."""
        ch = channel if channel is not None else (0 if weight > 0 else 1)
        msg = C.create_string_buffer(MSG_LEN)
        _check(self._lib.gf_inject_spike(self._model, self._data, self.populations.index(population), neuron, ch,
                                         float(weight), int(t_us), msg, MSG_LEN), msg)

    def set_current(self, population: str, neuron: int, current_pa: float) -> None:
        _check(self._lib.gf_set_current(self._model, self._data, self.populations.index(population), neuron,
                                        float(current_pa)))

    def neuron(self, population: str, neuron: int) -> dict[str, float]:
        st = _NeuronState()
        _check(self._lib.gf_neuron(self._model, self._data, self.populations.index(population), neuron,
                                   C.byref(st)))
        return {"v_m": st.v_m, "i_ex": st.i_ex, "i_in": st.i_in, "gain": st.gain,
                "refractory_steps": st.refractory_steps}

    # ---- spike record -------------------------------------------------------------------------
    def record(self, capacity: int) -> None:
        """Record the spikes of the following advance calls (capacity 0 stops recording)."""
        self._record = np.zeros(capacity, dtype=SPIKE_DTYPE) if capacity else None
        ptr = self._record.ctypes.data if self._record is not None else None
        self._lib.gf_record_spikes(self._data, ptr, capacity)

    def recorded(self, clear: bool = True) -> np.ndarray:
        """The recorded spikes (t_us, population, neuron); raises if spikes were lost."""
        lost = C.c_size_t()
        n = self._lib.gf_recorded_spikes(self._data, C.byref(lost))
        if lost.value:
            raise SnnError(4, f"spike record: {lost.value} spikes beyond the capacity {len(self._record)}")
        out = self._record[:n].copy() if self._record is not None else np.zeros(0, SPIKE_DTYPE)
        if clear:
            self._lib.gf_clear_spike_record(self._data)
        return out

    # ---- state --------------------------------------------------------------------------------
    @property
    def state_size(self) -> int:
        return self._lib.gf_state_size(self._model)

    def save_state(self) -> bytes:
        buf = C.create_string_buffer(self.state_size)
        _check(self._lib.gf_state_save(self._model, self._data, buf, len(buf)))
        return buf.raw

    def load_state(self, image: bytes) -> None:
        msg = C.create_string_buffer(MSG_LEN)
        _check(self._lib.gf_state_load(self._model, self._data, image, len(image), msg, MSG_LEN), msg)


def events(x, y, t_us, polarity=1) -> np.ndarray:
    """A camera event array from coordinate and time sequences (polarity scalar or sequence)."""
    x = np.asarray(x)
    ev = np.zeros(len(x), dtype=EVENT_DTYPE)
    ev["x"], ev["y"], ev["t_us"], ev["polarity"] = x, y, t_us, polarity
    return ev
