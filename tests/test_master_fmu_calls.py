"""The FMU brain calls the FMU's C functions directly (buffers made once): a call the FMU refuses still stops the
step with one line naming the FMI function, as FMPy's own wrappers would."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.brains import Events, FmuBrain
from cosim.config import BrainConfig


@pytest.mark.parametrize("kind, function", [("fmi3", "fmi3SetInt32"), ("fmi2", "fmi2SetInteger")])
def test_a_refused_fmi_call_names_the_function(kind, function):
    brain = FmuBrain(BrainConfig(kind=kind), capacity=100)
    try:
        ok = Events(np.array([3], np.int16), np.array([4], np.int16), np.array([1], np.int8), np.array([4999], np.int64))
        brain.step(0, 5000, ok)
        late = Events(ok.x, ok.y, ok.polarity, np.array([3000], np.int64))  # before the interval [5000, 10000)
        with pytest.raises(RuntimeError, match=rf"at t = 5000 us: {function} failed with status 3 \(error\)"):
            brain.step(5000, 10000, late)
    finally:
        brain.close()
