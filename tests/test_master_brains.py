"""The three SNN hosts behind the brain interface: same events in, same read-out and spike counts out, also when an
interval holds more events than the host takes at once."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.brains import CoreBrain, Events, FmuBrain, _splits
from cosim.config import BrainConfig

STEP_US = 5000


def _burst_events(steps: int, per_step: int, seed: int = 0) -> list[Events]:
    """Moving bars of events over the 128 x 40 sensor, `per_step` events per communication step."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(steps):
        t = np.sort(rng.integers(k * STEP_US, (k + 1) * STEP_US, per_step)).astype(np.int64)
        column = (k * 3 + rng.integers(0, 6, per_step)) % 128
        out.append(Events(column.astype(np.int32), rng.integers(0, 40, per_step).astype(np.int32),
                          rng.integers(0, 2, per_step).astype(np.int32), t))
    return out


def _drive(brain, inputs: list[Events]) -> list[tuple]:
    trace = [tuple(brain.initial_output())]
    for k, events in enumerate(inputs):
        out = brain.step(k * STEP_US, (k + 1) * STEP_US, events)
        trace.append((*out, *brain.spike_counts().tolist()))
    brain.close()
    return trace


def test_splitting_an_interval_changes_nothing():
    inputs = _burst_events(60, 1800)
    whole = _drive(CoreBrain(BrainConfig(kind="c"), capacity=4000), inputs)
    split = _drive(CoreBrain(BrainConfig(kind="c"), capacity=700), inputs)
    assert whole == split
    assert sum(row[5] for row in whole[1:]) > 0  # SPTC (the first population) spiked: the input acts


def test_splits_stay_on_the_snn_grid_and_under_capacity():
    events = _burst_events(1, 2500)[0]
    pieces = _splits(0, STEP_US, events, 1000)
    assert pieces[0][0] == 0 and pieces[-1][1] == STEP_US
    assert all(a % 100 == 0 and b % 100 == 0 and a < b for a, b, _ in pieces)
    assert all(b == c for (_, b, _), (c, _, _) in zip(pieces, pieces[1:]))
    assert all(p.count <= 1000 for _, _, p in pieces)
    assert sum(p.count for _, _, p in pieces) == 2500


@pytest.mark.parametrize("kind", ["fmi3", "fmi2"])
def test_fmu_hosts_match_the_direct_core(kind):
    inputs = _burst_events(60, 1200)  # over the FMI 2.0 FMU's 1000 inputs: that host splits every step
    config = BrainConfig(kind=kind, seed=7)
    reference = _drive(CoreBrain(BrainConfig(kind="c", seed=7), capacity=4000), inputs)
    assert _drive(FmuBrain(config, capacity=2000), inputs) == reference


def test_fmu_reports_every_core_parameter_and_rejects_unknown_ones():
    brain = FmuBrain(BrainConfig(kind="fmi3", parameters={"tau_fac": 25.0}))
    try:
        assert brain.parameters["tau_fac"] == 25.0
        assert {"velocity_gain", "poisson_rate", "n_connect"} <= set(brain.parameters)
    finally:
        brain.close()
    from cosim.errors import UserError

    with pytest.raises(UserError, match="'tau_facc' is not a parameter of GapFinderSNN.fmu; did you mean tau_fac"):
        FmuBrain(BrainConfig(kind="fmi3", parameters={"tau_facc": 1.0}))
