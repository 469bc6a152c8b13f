"""The FMU brain calls the FMU's C functions directly (buffers made once): a call the FMU refuses still stops the
step with one line naming the FMI function, as FMPy's own wrappers would.

Each case runs in a fresh process, so that what FMPy prints for it is all there is on its standard output (FMPy's
FMI 2.0 logger proxy is one per process; cosim.fmu_drive keeps one logger registered there for the process)."""

from __future__ import annotations

import subprocess
import sys

import pytest

STEP_TWICE = """
import numpy as np
from cosim.brains import Events, FmuBrain
from cosim.config import BrainConfig
brain = FmuBrain(BrainConfig(kind={kind!r}), capacity=100)
try:
    ok = Events(np.array([3], np.int16), np.array([4], np.int16), np.array([1], np.int8), np.array([4999], np.int64))
    brain.step(0, 5000, ok)
    print("first step done")
    late = Events(ok.x, ok.y, ok.polarity, np.array([3000], np.int64))  # before the interval [5000, 10000)
    brain.step(5000, 10000, late)
except RuntimeError as err:
    print(err)
finally:
    brain.close()
"""


@pytest.mark.parametrize("kind, function", [("fmi3", "fmi3SetInt32"), ("fmi2", "fmi2SetInteger")])
def test_a_refused_fmi_call_names_the_function(kind, function):
    done = subprocess.run([sys.executable, "-c", STEP_TWICE.format(kind=kind)], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()  # the FMU's log message comes between them (FMPy prints it)
    assert lines[0] == "first step done"
    assert lines[-1].endswith(f"at t = 5000 us: {function} failed with status 3 (error).")
    assert "events.t_us[1] = -2000 is out of range" in done.stdout
