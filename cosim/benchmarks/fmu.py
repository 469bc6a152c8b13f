"""`cosim bench fmu`: the cost of one 5 ms doStep of the GapFinderSNN FMUs called from FMPy, against the same work
through the SNN's C API directly (the C program gf_fmu_replay, measured in the same run).

Work: the FMUs' reference recording (2 s of a 128 x 40 event camera past gratings, 200 Hz frames, about 820
events per 5 ms step, the typical load under the sensor's 1000-event cap): per step the events go in (count and
the four Int32 arrays in FMI 3.0, 4 x n scalar Integers in FMI 2.0), then doStep, then all outputs are read.
Each figure is the best of three passes over the 400 steps, in CPU time of the calling thread (the machine is
shared by several processes; wall time would measure the others); instantiation and initialization are not
timed. overhead_pct = (FMU - direct) / direct. FMI 3.0 also with its spike list off (spikes.list_capacity 0),
at the default (1) and at the 16384 of `cosim run`, then read whole after every step (list_us: its extra cost).
FMU states (a rollback: get, set, and their serialized form), per call after 1 s of the recording, best of three
passes of 50 calls (get into 50 new states, set each, serialize each into one image kept at a time, deserialize
that image into each) after a round that is not counted, with state_rollback_steps = (get + set) / doStep: what
one saved-and-restored state costs in 5 ms steps.
"""

from __future__ import annotations

import re
import subprocess
import time
from typing import Iterator

import numpy as np

from cosim import fmu_paths
from cosim.errors import UserError
from cosim.fmu_drive import FmuRunner

STEP_US = 5000
STOP_US = 2_000_000
PASSES = 3


def _load_steps(path) -> list[tuple[np.ndarray, ...]]:
    events = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.int64, ndmin=2)
    t = events[:, 0]
    steps = []
    for t0 in range(0, STOP_US, STEP_US):
        a, b = np.searchsorted(t, [t0, t0 + STEP_US])
        piece = events[a:b]
        steps.append((piece[:, 1].astype(np.int32), piece[:, 2].astype(np.int32), piece[:, 3].astype(np.int32),
                      (piece[:, 0] - t0).astype(np.int32)))
    return steps


def _fmu_step_us(kind: str, steps, spike_list: int | None = None) -> float:
    best = float("inf")
    h = STEP_US * 1e-6
    for _ in range(PASSES):
        runner = FmuRunner(fmu_paths.fmu_path(kind), instance_name=f"bench_{kind}", spike_list=spike_list)
        try:
            start = time.thread_time()
            for k, (x, y, p, t) in enumerate(steps):
                runner.step(k * h, h, x, y, p, t)
                runner.read()
                if spike_list:
                    runner.read_spike_list()
            best = min(best, time.thread_time() - start)
        finally:
            runner.close()
    return best / len(steps) * 1e6


STATE_CALLS = 50


def _state_us(kind: str, steps) -> dict[str, float]:
    """CPU us per FMU state call, after half the recording (a network in full activity)."""
    runner = FmuRunner(fmu_paths.fmu_path(kind), instance_name=f"bench_state_{kind}")
    h = STEP_US * 1e-6
    best = dict.fromkeys(("get", "set", "serialize", "deserialize"), float("inf"))
    try:
        for k, (x, y, p, t) in enumerate(steps[: len(steps) // 2]):
            runner.step(k * h, h, x, y, p, t)
        fmu = runner.fmu
        for _ in range(PASSES):
            start = time.thread_time()
            states = [fmu.getFMUState() for _ in range(STATE_CALLS)]
            got = time.thread_time()
            for state in states:
                fmu.setFMUState(state)
            done = time.thread_time()
            for state in states:  # one image at a time, as a checkpointing master keeps them
                image = fmu.serializeFMUState(state)
            serialized = time.thread_time()
            for state in states:  # into the states made above: no allocation in the timed calls
                fmu.deserializeFMUState(image, state)
            deserialized = time.thread_time()
            for state in states:
                fmu.freeFMUState(state)
            for key, seconds in (("get", got - start), ("set", done - got), ("serialize", serialized - done),
                                 ("deserialize", deserialized - serialized)):
                best[key] = min(best[key], seconds / STATE_CALLS * 1e6)
    finally:
        runner.close()
    return best


def _direct_step_us(events_file) -> float:
    result = subprocess.run([str(fmu_paths.tool("gf_fmu_replay")), "bench", str(events_file), "--step-us",
                             str(STEP_US), "--stop-us", str(STOP_US), "--repeat", str(PASSES)],
                            capture_output=True, text=True)
    m = re.search(r"^step_us: ([0-9.]+)$", result.stdout, re.M)
    if result.returncode != 0 or not m:
        raise UserError(f"gf_fmu_replay bench failed: {result.stderr.strip() or result.stdout.strip()}")
    return float(m.group(1))


def run() -> Iterator[tuple[str, object]]:
    events_file = fmu_paths.reference_file("events.csv")
    steps = _load_steps(events_file)
    yield "fmu.steps", len(steps)
    yield "fmu.events_per_step", f"{np.mean([len(s[3]) for s in steps]):.1f}"
    direct = _direct_step_us(events_file)
    fmi3 = _fmu_step_us("fmi3", steps)
    fmi2 = _fmu_step_us("fmi2", steps)
    list_off = _fmu_step_us("fmi3", steps, spike_list=0)
    list_on = _fmu_step_us("fmi3", steps, spike_list=16384)
    yield "fmu.direct.step_us", f"{direct:.1f}"
    yield "fmu.fmi3.step_us", f"{fmi3:.1f}"
    yield "fmu.fmi3.list_off.step_us", f"{list_off:.1f}"
    yield "fmu.fmi3.list_16384.step_us", f"{list_on:.1f}"
    yield "fmu.fmi3.list_us", f"{list_on - list_off:.1f}"
    yield "fmu.fmi2.step_us", f"{fmi2:.1f}"
    yield "fmu.overhead_pct", f"{(fmi3 - direct) / direct * 100:.1f}"
    yield "fmu.fmi2.overhead_pct", f"{(fmi2 - direct) / direct * 100:.1f}"
    # a round whose figures are dropped: until it had freed an FMU state, this process faulted in 0.7 MB of fresh
    # memory at every serialize (172 page faults, ~250 us), so the first FMU measured looked several times dearer
    # than the second, whichever it was (docs/fmu.md, FMU state)
    _state_us("fmi3", steps)
    for kind, step_us in (("fmi3", fmi3), ("fmi2", fmi2)):
        state = _state_us(kind, steps)
        for key, us in state.items():
            yield f"fmu.{kind}.state_{key}_us", f"{us:.1f}"
        yield f"fmu.{kind}.state_rollback_steps", f"{(state['get'] + state['set']) / step_us:.2f}"
