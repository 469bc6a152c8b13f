"""The decision network (spec appendix A.5-A.6): MOT waves, ET U-turn, intersaccades, saccadic
suppression, and winners opposite to optic flow."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.snn import Snn, events

CHAIN_STEP_US = 10_400


def pop_spikes(sp: np.ndarray, snn: Snn, name: str) -> np.ndarray:
    return sp[sp["population"] == snn.populations.index(name)]


def grating_events(t0_us: int, t1_us: int, columns=range(128), freq_hz=5.0, period_deg=20.0, frame_us=5000):
    """Events of a drifting square-wave grating (pixel centres spread uniformly over 140 degrees): every
    pixel whose bar colour changed since the previous 5 ms frame emits one event at the frame time."""
    xs = np.array(list(columns))
    angle = (xs + 0.5) * 140.0 / 128

    def bright(t_us):
        phase = angle / period_deg - freq_hz * t_us * 1e-6
        return (phase - np.floor(phase)) < 0.5

    parts = []
    prev = bright(t0_us - frame_us)
    for t in range(t0_us, t1_us, frame_us):
        now = bright(t)
        for x in xs[now != prev]:
            parts.append(events(np.full(40, x), np.arange(40), np.full(40, t), polarity=int(now[xs == x][0])))
        prev = now
    return np.concatenate(parts) if parts else events([], [], [])


def feed(snn: Snn, ev: np.ndarray, t_end_us: int, step_us: int = 20_000) -> None:
    for a in range(snn.time_us, t_end_us, step_us):
        snn.push_events(ev[(ev["t_us"] >= a) & (ev["t_us"] < a + step_us)])
        snn.advance(a + step_us)


def decisions(sp: np.ndarray, snn: Snn):
    """Decision times (WTA spikes closer than 5 ms are one decision) and intersaccades (from the last MOT
    spike of a turn to the next decision), in ms."""
    t = np.unique(pop_spikes(sp, snn, "WTA")["t_us"])
    dec = [t[0]]
    for x in t[1:]:
        if x - dec[-1] > 5000:
            dec.append(x)
    mot = np.sort(np.concatenate([pop_spikes(sp, snn, "MOT1")["t_us"], pop_spikes(sp, snn, "MOT2")["t_us"]]))
    inter = []
    for a, b in zip(dec[:-1], dec[1:]):
        m = mot[(mot > a) & (mot < b)]
        if len(m):
            inter.append((b - m.max()) / 1000)
    return np.array(dec), np.array(inter)


@pytest.mark.parametrize("column", [0, 5, 8, 9, 12, 20, 28, 31])
def test_mot_wave_length_per_winning_column(column):
    for wta_col, mot in ((column, "MOT1"), (63 - column, "MOT2")):
        snn = Snn(poisson_rate=0, et_poisson_rate=0)
        snn.record(10_000)
        snn.inject("WTA", wta_col, 20_000.0, 10_000)
        snn.advance(1_500_000)
        sp = pop_spikes(snn.recorded(), snn, mot)
        n = 46 if column <= 8 else 64 - 2 * column
        assert len(sp) == n and len(np.unique(sp["neuron"])) == n  # each neuron of the wave fires once
        assert sp["neuron"].min() == 96 - n and sp["neuron"].max() == 95
        span = sp["t_us"].max() - sp["t_us"].min()
        assert span == (n - 1) * CHAIN_STEP_US
        other = "MOT2" if mot == "MOT1" else "MOT1"
        assert snn.spike_counts()[other] == 0


def test_turn_command_follows_the_wave():
    snn = Snn(poisson_rate=0, et_poisson_rate=0)
    snn.inject("WTA", 20, 20_000.0, 10_000)
    snn.advance(20_000)
    out = snn.outputs()
    assert (out.turning, out.yaw_rate, out.forward_velocity, out.winner) == (1, 4.0, 0.15, 20)
    snn.advance(10_000 + 23 * CHAIN_STEP_US + 20_000)  # 24-neuron wave + hold
    assert snn.outputs().turning == 1
    snn.advance(snn.time_us + 20_000)
    out = snn.outputs()
    assert out.turning == 0 and out.yaw_rate == 0.0 and out.forward_velocity == pytest.approx(1.0, abs=0.01)


def test_et_u_turn_when_wta_held_silent():
    snn = Snn(seed=5)
    for c in range(64):
        snn.set_current("WTA", c, -2000.0)
    snn.record(200_000)
    snn.advance(12_000_000)
    sp = snn.recorded()
    assert len(pop_spikes(sp, snn, "WTA")) == 0
    et = pop_spikes(sp, snn, "ET")["t_us"]
    assert len(et) >= 5
    period = np.diff(et).mean() / 1e6
    assert 1.6 < period < 1.95  # spec: ~1.76 s = 988 ms wave + ~775 ms
    mot1 = pop_spikes(sp, snn, "MOT1")
    first = mot1[(mot1["t_us"] > et[0]) & (mot1["t_us"] < et[1])]
    assert len(first) == 96 and sorted(first["neuron"]) == list(range(96))  # a full wave: the U-turn
    assert len(pop_spikes(sp, snn, "MOT2")) == 0


def test_intersaccade_without_optic_flow():
    snn = Snn(seed=3)
    snn.record(3_000_000)
    snn.advance(60_000_000)
    sp = snn.recorded()
    dec, inter = decisions(sp, snn)
    assert len(inter) > 60
    # NEST: 481 +- 25 ms per intersaccade (spec A.6; the independent NEST 3.10 run of spec 9: 477 +- 19), so the mean
    # of more than 60 is known to about +-3 ms; +-25 ms let a 5 % error in wta_tau_syn_in pass
    assert abs(inter.mean() - 481) < 10
    wta, gi = len(pop_spikes(sp, snn, "WTA")), len(pop_spikes(sp, snn, "GI"))
    assert 27 < gi / wta < 31  # NEST: ~29 (spec A.6), ~28 (spec 9) GI spikes per WTA spike
    assert len(pop_spikes(sp, snn, "ET")) == 0
    cols = pop_spikes(sp, snn, "WTA")["neuron"]
    assert (cols < 32).sum() > 10 and (cols >= 32).sum() > 10  # winners on both halves


def test_saccadic_suppression():
    snn = Snn(poisson_rate=0, et_poisson_rate=0)
    # every macropixel of rows 0-3 gets all four pixels every 20 ms: the SPTC fire throughout
    xs, ys = np.meshgrid(np.arange(128), np.arange(8))
    ev = np.concatenate([events(xs.ravel(), ys.ravel(), np.full(xs.size, t)) for t in range(0, 2_000_000, 20_000)])
    snn.record(2_000_000)
    snn.inject("MOT1", 72, 10_000.0, 600_000)  # a turn: 24-neuron wave, 0.6 .. 0.84 s
    feed(snn, ev, 2_000_000)
    rec = snn.recorded()
    assert len(pop_spikes(rec, snn, "MOT1")) == 24
    sp = pop_spikes(rec, snn, "SPTC")["t_us"]
    before = ((sp > 200_000) & (sp < 600_000)).sum()
    during = ((sp > 601_000) & (sp < 850_000)).sum()
    assert before > 1000 and during == 0
    assert ((sp > 1_500_000) & (sp < 1_900_000)).sum() > 1000  # vision is back after the turn


def test_optic_flow_on_one_side_sends_winners_to_the_other():
    snn = Snn(seed=2)
    ev = grating_events(0, 8_000_000, columns=range(64))  # left half of the image
    snn.record(4_000_000)
    feed(snn, ev, 8_000_000)
    wta = pop_spikes(snn.recorded(), snn, "WTA")
    late = wta[wta["t_us"] > 1_000_000]["neuron"]
    assert len(late) >= 3
    assert np.all(late >= 32)


def test_ofi_rate_estimate_of_a_regular_train():
    """A.7: a regular 10 Hz OFI train reads 10 Hz on average (unit-area kernel of spec 4.2)."""
    snn = Snn(poisson_rate=0, et_poisson_rate=0, ofi_tau_syn_ex=0.1)
    for k in range(60):
        snn.inject("OFI", 0, 1e6, 100_000 * k + 50_000)
    samples = []
    for t in range(1_000_000, 6_000_000, 1000):
        snn.advance(t)
        samples.append(snn.outputs().ofi_rate_hz)
    assert abs(np.mean(samples) - 10.0) < 0.05
    assert max(samples) < 40 and min(samples) > 0
    snn.advance(6_000_000)
    out = snn.outputs()
    assert out.forward_velocity == pytest.approx(1.0 - 0.001 * out.ofi_rate_hz)
