"""The TDE (iaf_psc_exp_semd of the NEST network): the response table of spec 2.3 spike for spike for
both weight profiles, and the direction preference of the two populations."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.snn import Snn, events

TABLE = {  # dt (ms): (profile P count, profile A count)
    -5: (0, 0), 0: (66, 18), 1: (65, 17), 2: (64, 16), 5: (61, 14), 10: (56, 10), 15: (52, 7), 20: (47, 5),
    30: (38, 2), 40: (29, 0), 50: (20, 0), 60: (12, 0), 80: (2, 0), 100: (0, 0),
}
NEURON = 5 * 64 + 10
FAC_T_US = 10_000


def response(snn: Snn, population: str, dt_ms: float | None, w_fac: float, w_trig: float) -> np.ndarray:
    """Output spike times (ms after the trigger) for one facilitator spike and one trigger spike dt later."""
    if w_fac:
        snn.inject(population, NEURON, w_fac, FAC_T_US, channel=1)
    trig = FAC_T_US + int(round((dt_ms or 0) * 1000))
    if dt_ms is not None:
        snn.inject(population, NEURON, w_trig, trig, channel=0)
    snn.record(10_000)
    snn.advance(400_000)
    sp = snn.recorded()
    sp = sp[sp["population"] == snn.populations.index(population)]
    assert np.all(sp["neuron"] == NEURON)
    return (sp["t_us"] - trig) / 1000.0


@pytest.mark.parametrize("profile", ["P", "A"])
def test_response_table(profile):
    col = 0 if profile == "P" else 1
    w_fac = 4000.0 if profile == "P" else 20.0
    counts = {}
    for dt, expected in TABLE.items():
        for population in ("TDE_LR", "TDE_RL"):
            snn = Snn(profile=profile, poisson_rate=0, et_poisson_rate=0)
            t = response(snn, population, dt, w_fac, 4000.0)
            counts[dt] = len(t)
            assert len(t) == expected[col], (profile, population, dt)
    spans = {"P": (0.2, 95.5), "A": (0.2, 38.8)}[profile]
    t = response(Snn(profile=profile, poisson_rate=0, et_poisson_rate=0), "TDE_LR", 0, w_fac, 4000.0)
    assert (round(t.min(), 1), round(t.max(), 1)) == spans
    assert all(counts[a] >= counts[b] for a, b in zip(sorted(counts)[1:], sorted(counts)[2:]))  # monotone


def test_trigger_alone_and_facilitator_alone_are_silent():
    snn = Snn(poisson_rate=0, et_poisson_rate=0)
    assert len(response(snn, "TDE_LR", 0, 0.0, 4000.0)) == 0
    snn = Snn(poisson_rate=0, et_poisson_rate=0)
    assert len(response(snn, "TDE_LR", None, 4000.0, 0.0)) == 0


def moving_bar(direction: int, speed_cols_per_ms: float = 0.1):
    """A vertical edge sweeping over macropixel columns 10..30 of rows 4..9 (all four pixels per macropixel)."""
    xs, ys, ts = [], [], []
    for i, col in enumerate(range(10, 31)):
        c = col if direction > 0 else 40 - col
        t = 5000 + int(i / speed_cols_per_ms * 1000)
        for r in range(4, 10):
            for dx in (0, 1):
                for dy in (0, 1):
                    xs.append(2 * c + dx), ys.append(2 * r + dy), ts.append(t)
    return events(xs, ys, ts)


@pytest.mark.parametrize("profile", ["P", "A"])
def test_populations_prefer_opposite_directions(profile):
    counts = {}
    for direction in (+1, -1):
        snn = Snn(profile=profile, poisson_rate=0, et_poisson_rate=0)
        snn.push_events(moving_bar(direction))
        snn.advance(600_000)
        counts[direction] = snn.spike_counts()
    right, left = counts[+1], counts[-1]
    assert right["TDE_LR"] > 3 * right["TDE_RL"]
    assert left["TDE_RL"] > 3 * left["TDE_LR"]
    assert right["TDE_LR"] > 100 and left["TDE_RL"] > 100


def test_printed_wiring_prefers_the_same_direction_in_both_populations():
    counts = {}
    for direction in (+1, -1):
        snn = Snn(poisson_rate=0, et_poisson_rate=0, tde_printed_wiring=1)
        snn.push_events(moving_bar(direction))
        snn.advance(600_000)
        counts[direction] = snn.spike_counts()
    assert counts[+1]["TDE_LR"] > 3 * counts[-1]["TDE_LR"]  # model spec 0.3 (3): LR prefers +x ...
    assert counts[+1]["TDE_RL"] > 3 * counts[-1]["TDE_RL"]  # ... and as printed, RL also prefers +x
