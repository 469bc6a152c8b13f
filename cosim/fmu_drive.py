"""Drive one GapFinderSNN FMU (FMI 3.0 or 2.0) through FMPy: events in, outputs out, one doStep per call.

`run_input_file` replays an FMPy-format input file (the one the FMU carries under resources/) and returns the
outputs the way `fmpy simulate` records them. FMPy 0.3.32's own `simulate` cannot feed discrete array inputs
from a CSV file (its Input class fails on array columns), so the FMI 3.0 FMU is stepped here with FMPy's
FMU3Slave; the FMI 2.0 FMU also works with `fmpy simulate` itself (tests compare both paths).
"""

from __future__ import annotations

import ctypes
import shutil
from pathlib import Path

import numpy as np

OUTPUTS_FLOAT = ("forward_velocity", "yaw_rate", "ofi_rate")
OUTPUTS_INT = ("turning", "winner")
EVENT_FIELDS = ("events.x", "events.y", "events.polarity", "events.t_us")


def spike_count_names(variables) -> tuple[str, ...]:
    """The spike counters spikes.<population> (FMI 3.0 also has the spike list spikes.list_*)."""
    return tuple(n for n in variables if n.startswith("spikes.") and not n.startswith("spikes.list_"))


# FMPy formats FMI 2.0 log messages (variadic) in a native proxy that holds ONE logger for the whole process: the
# one registered last. A logger that goes away with its instance would leave it pointing at freed memory, and the
# next message of any FMI 2.0 instance would crash the process. So this module registers one logger for the process
# and routes each message by instance name: to the log of an instance that asked for one, else printed as FMPy does.
_logs: dict[bytes, list[str]] = {}
_fmi2_callbacks = None


def _fmi2_message(env, name, status, category, message) -> None:
    log = _logs.get(name)
    if log is None:
        from fmpy.fmi2 import printLogMessage
        printLogMessage(env, name, status, category, message)
    else:
        log.append(f"{category.decode()}: {message.decode()}")


def _fmi2_logging_callbacks():
    global _fmi2_callbacks
    if _fmi2_callbacks is None:
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE)
        from fmpy.logging import addLoggerProxy

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(_fmi2_message)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(callbacks))
        _fmi2_callbacks = callbacks
    return _fmi2_callbacks


def instantiate_with_log(fmu, fmi3: bool, log: list[str]) -> None:
    """Instantiate an FMPy slave with the FMU's messages ("category: message") appended to `log` until
    stop_log; then they are printed as FMPy prints them. The instance gets a name no other logged one has."""
    name = fmu.instanceName
    while name.encode() in _logs:
        name += "'"
    fmu.instanceName = name
    _logs[name.encode()] = log
    if fmi3:
        def on_message(env, status, category, message):
            target = _logs.get(name.encode())
            if target is None:
                from fmpy.fmi3 import printLogMessage
                printLogMessage(env, status, category, message)
            else:
                target.append(f"{category.decode()}: {message.decode()}")

        fmu.instantiate(logMessage=on_message)
    else:
        fmu.instantiate(callbacks=_fmi2_logging_callbacks())


def stop_log(fmu, log: list[str]) -> None:
    """The FMU's messages are printed again (if `log` still receives them: a later instance may have its name)."""
    name = fmu.instanceName.encode()
    if _logs.get(name) is log:
        del _logs[name]


class FmuRunner:
    """One instance of a GapFinderSNN FMU; parameters are set during initialization. `spike_list` (FMI 3.0): the
    spikes.list_capacity to configure (None: the FMU's default)."""

    def __init__(self, path: Path, parameters: dict[str, float] | None = None, instance_name: str = "runner",
                 log: list[str] | None = None, spike_list: int | None = None) -> None:
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self.description = fmpy.read_model_description(str(path))
        self.fmi3 = self.description.fmiVersion.startswith("3")
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.spike_names = spike_count_names(self.variables)
        self._unzipped = fmpy.extract(str(path))
        cls = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = cls(guid=self.description.guid, unzipDirectory=self._unzipped, instanceName=instance_name,
                       modelIdentifier=self.description.coSimulation.modelIdentifier)
        self._log = log
        try:
            self._instantiate()
            if spike_list is not None and self.fmi3:
                self.fmu.enterConfigurationMode()
                self.set("spikes.list_capacity", spike_list)
                self.fmu.exitConfigurationMode()
            self._initialize(parameters or {})
        except BaseException:
            self.close()
            raise
        self.capacity = 1000
        self.spike_list = int(self.fmu.getUInt64([self.variables["spikes.list_capacity"].valueReference])[0]) \
            if self.fmi3 else 0
        self._prepare_io()

    def _vrs(self, names) -> np.ndarray:
        return np.array([self.variables[n].valueReference for n in names], np.uint32)

    def _instantiate(self) -> None:
        if self._log is None:
            self.fmu.instantiate()
        else:
            instantiate_with_log(self.fmu, self.fmi3, self._log)

    def _initialize(self, parameters: dict[str, float]) -> None:
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.exitInitializationMode()

    def set(self, name: str, value: float) -> None:
        v = self.variables[name]
        setter = {"Float64": "setFloat64", "Real": "setReal", "Int32": "setInt32", "Integer": "setInteger",
                  "UInt64": "setUInt64"}[v.type]
        getattr(self.fmu, setter)([v.valueReference], [value if v.type in ("Float64", "Real") else int(value)])

    def _prepare_io(self) -> None:
        """Value references and buffers of the per-step calls, with their C pointers made once."""
        P = ctypes.POINTER
        self._count = np.zeros(1, np.int32)
        self._count_vr = self._vrs(["events.count"])
        self._out_vrs = [self._vrs(OUTPUTS_FLOAT), self._vrs(OUTPUTS_INT), self._vrs(self.spike_names)]
        self._out = [np.zeros(len(OUTPUTS_FLOAT), np.float64), np.zeros(len(OUTPUTS_INT), np.int32),
                     np.zeros(len(self.spike_names), np.uint32 if self.fmi3 else np.int32)]
        if self.fmi3:
            self._array_vrs = self._vrs(EVENT_FIELDS)
            self._values = np.zeros((4, self.capacity), np.int32)
            self._count_args = (self._count_vr.ctypes.data_as(P(ctypes.c_uint32)), 1,
                                self._count.ctypes.data_as(P(ctypes.c_int32)), 1)
            self._array_args = (self._array_vrs.ctypes.data_as(P(ctypes.c_uint32)), 4,
                                self._values.ctypes.data_as(P(ctypes.c_int32)), self._values.size)
            self._get = (self.fmu.fmi3GetFloat64, self.fmu.fmi3GetInt32, self.fmu.fmi3GetUInt32)
            flags = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
            self._step_flags = tuple(ctypes.byref(f) for f in flags)
            self._step_flag_values = flags  # keeps the referenced objects alive
        else:
            self._scalar_vrs = np.array([[self.variables[f"{f}[{i + 1}]"].valueReference for i in range(self.capacity)]
                                         for f in EVENT_FIELDS], np.uint32)
            self._get = (self.fmu.fmi2GetReal, self.fmu.fmi2GetInteger, self.fmu.fmi2GetInteger)
        self._out_args = [(vrs.ctypes.data_as(P(ctypes.c_uint32)), len(vrs), out.ctypes.data_as(P(_ctype(out))))
                          for vrs, out in zip(self._out_vrs, self._out)]

    def step(self, t: float, h: float, x=(), y=(), polarity=(), t_us=()) -> None:
        """Events of [t, t + h) (t_us relative to t) as inputs, then one doStep."""
        n = len(t_us)
        self._count[0] = n
        if self.fmi3:
            component, set_int32 = self.fmu.component, self.fmu.fmi3SetInt32
            set_int32(component, *self._count_args)
            if n:
                v = self._values
                v[0, :n], v[1, :n], v[2, :n], v[3, :n] = x, y, polarity, t_us
                set_int32(component, *self._array_args)
        else:
            self._set_int32(self._count_vr, self._count)
            if n:
                vrs = np.ascontiguousarray(self._scalar_vrs[:, :n]).reshape(-1)
                values = np.concatenate([x, y, polarity, t_us]).astype(np.int32)
                self._set_int32(vrs, values)
        if self.fmi3:
            self.fmu.fmi3DoStep(self.fmu.component, t, h, True, *self._step_flags)
        else:
            self.fmu.fmi2DoStep(self.fmu.component, t, h, True)

    def _set_int32(self, vrs: np.ndarray, values: np.ndarray) -> None:
        """FMI 2.0: the scalar event inputs of this step (their value references change with n)."""
        vr_p = vrs.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32))
        val_p = values.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))
        self.fmu.fmi2SetInteger(self.fmu.component, vr_p, len(vrs), val_p)

    def read(self) -> list[np.ndarray]:
        """The outputs into [floats (OUTPUTS_FLOAT), ints (OUTPUTS_INT), spike counts (spike_names)]."""
        for get, (vr_p, n, out_p) in zip(self._get, self._out_args):
            if self.fmi3:
                get(self.fmu.component, vr_p, n, out_p, n)
            else:
                get(self.fmu.component, vr_p, n, out_p)
        return self._out

    def read_spike_list(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """FMI 3.0: the spike list of the last doStep as (population, neuron, t_us) arrays of spikes.list_count."""
        P = ctypes.POINTER
        if not hasattr(self, "_list"):
            self._list_head, self._list_ids = np.zeros(2, np.uint32), np.zeros(2 * self.spike_list, np.uint32)
            self._list_t = np.zeros(self.spike_list, np.int32)
            calls = [(self.fmu.fmi3GetUInt32, ("spikes.list_count", "spikes.list_lost"), self._list_head),
                     (self.fmu.fmi3GetUInt32, ("spikes.list_population", "spikes.list_neuron"), self._list_ids),
                     (self.fmu.fmi3GetInt32, ("spikes.list_t_us",), self._list_t)]
            self._list = [(get, self._vrs(names), out) for get, names, out in calls]
        for get, vrs, out in self._list:
            get(self.fmu.component, vrs.ctypes.data_as(P(ctypes.c_uint32)), len(vrs),
                out.ctypes.data_as(P(_ctype(out))), out.size)
        n = int(self._list_head[0])
        return self._list_ids[:n], self._list_ids[self.spike_list:self.spike_list + n], self._list_t[:n]

    def outputs(self) -> dict[str, float]:
        """The outputs by name (floats for Float64/Real, ints otherwise)."""
        floats, ints, spikes = self.read()
        return {**dict(zip(OUTPUTS_FLOAT, floats.tolist())), **dict(zip(OUTPUTS_INT, ints.tolist())),
                **dict(zip(self.spike_names, spikes.tolist()))}

    def close(self) -> None:
        fmu = getattr(self, "fmu", None)
        if fmu is not None and getattr(fmu, "component", None):
            fmu.freeInstance()
            fmu.component = None
        if fmu is not None and self._log is not None:
            stop_log(fmu, self._log)
        shutil.rmtree(self._unzipped, ignore_errors=True)


def _ctype(array: np.ndarray):
    return {np.dtype(np.float64): ctypes.c_double, np.dtype(np.int32): ctypes.c_int32,
            np.dtype(np.uint32): ctypes.c_uint32}[array.dtype]


def run_input_file(path: Path, input_csv: Path, parameters: dict[str, float] | None = None) -> list[dict]:
    """Replays an FMPy input file: one doStep per row (to the next row's time); rows of outputs from t = 0."""
    from fmpy.util import read_csv

    table = read_csv(str(input_csv))
    runner = FmuRunner(path, parameters)
    try:
        rows = [{"time": 0.0, **runner.outputs()}]
        fmi3 = runner.fmi3
        for k in range(len(table) - 1):
            t, t_next = float(table["time"][k]), float(table["time"][k + 1])
            n = int(table["events.count"][k])
            if fmi3:
                fields = [np.asarray(table[f][k][:n], np.int32) for f in EVENT_FIELDS]
            else:
                fields = [np.array([table[f"{f}[{i + 1}]"][k] for i in range(n)], np.int32) for f in EVENT_FIELDS]
            runner.step(t, t_next - t, *fields)
            rows.append({"time": t_next, **runner.outputs()})
        return rows
    finally:
        runner.close()
