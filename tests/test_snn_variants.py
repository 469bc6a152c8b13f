"""The SpiNNaker robot network (spec 5) and the NRP's DC input (mode N, spec 6.3)."""

from __future__ import annotations

import numpy as np

from cosim.snn import Snn, events


def test_spinnaker_network_shape():
    snn = Snn(network="spinnaker", profile="A")
    assert snn.sizes == {"SPTC_ON": 1024, "SPTC_OFF": 1024, "TDE_TB_ON": 1024, "TDE_BT_ON": 1024,
                         "TDE_TB_OFF": 1024, "TDE_BT_OFF": 1024, "INT": 32, "WTA": 32, "GI": 1}
    assert snn.neuron_count == 6209


def sweep(direction: int, polarity: int):
    """An edge moving along the sensor's y axis over rows of 4x4 macropixels, one row per 20 ms."""
    xs, ys, ts = [], [], []
    for i, row in enumerate(range(4, 28)):
        r = row if direction > 0 else 31 - row
        for x in range(32, 96):
            for dy in range(4):
                xs.append(x), ys.append(4 * r + dy), ts.append(5000 + 20_000 * i)
    return events(xs, ys, ts, polarity=polarity)


def test_spinnaker_pathways_and_direction():
    counts = {}
    for direction in (+1, -1):
        snn = Snn(network="spinnaker", poisson_rate=0)
        snn.push_events(sweep(direction, polarity=1))
        snn.advance(800_000)
        counts[direction] = snn.spike_counts()
    down, up = counts[+1], counts[-1]
    assert down["SPTC_ON"] > 500 and down["SPTC_OFF"] == 0 and down["TDE_TB_OFF"] == 0
    assert down["TDE_TB_ON"] > 2 * down["TDE_BT_ON"]
    assert up["TDE_BT_ON"] > 2 * up["TDE_TB_ON"]
    assert down["INT"] > 0


def test_spinnaker_turns_toward_the_winner_at_constant_speed():
    snn = Snn(network="spinnaker", poisson_rate=0)
    snn.inject("WTA", 2, 50_000.0, 1000)
    snn.advance(5000)
    out = snn.outputs()
    assert out.winner == 2 and out.turning == 1 and out.yaw_rate == 4.0 and out.forward_velocity == 0.5
    # column 2 of 32 at a 60-degree lens: atan((62 - 8) / (64 / tan 30 deg)) = 25.9 deg, at 4 rad/s 113 ms
    snn.advance(1000 + 100 + 113_000 - 200)
    assert snn.outputs().turning == 1
    snn.advance(snn.time_us + 1000)
    assert snn.outputs().turning == 0 and snn.outputs().yaw_rate == 0.0


def test_mode_n_dc_window_from_the_latest_frame():
    snn = Snn(input_mode="N", poisson_rate=0, et_poisson_rate=0)
    snn.record(1000)
    # window 0: an early frame (macropixel 1) and the latest frame (macropixel 0, two pixels)
    snn.push_events(events([2, 0, 1], [0, 0, 0], [1000, 15_000, 15_000]))
    snn.advance(60_000)
    sp = snn.recorded()
    sptc = sp[sp["population"] == snn.populations.index("SPTC")]
    # DC 1 pA during window 1 (20..40 ms): a single spike 19.8 ms into the window, macropixel 0 only
    assert [(int(n), int(t)) for n, t in zip(sptc["neuron"], sptc["t_us"])] == [(0, 39_800)]


def test_mode_n_cap_keeps_a_random_subset():
    """Spec 6.3: a uniformly random subset of the frame's events, without replacement, drawn from the run's seed."""
    def kept(seed: int) -> list[int]:
        snn = Snn(input_mode="N", poisson_rate=0, et_poisson_rate=0, dc_event_cap=10, seed=seed)
        snn.record(1000)
        xs, ys = np.meshgrid(np.arange(0, 128, 2), np.arange(0, 40, 2))  # one pixel in each of the 1280 macropixels
        snn.push_events(events(xs.ravel(), ys.ravel(), np.full(xs.size, 5000)))
        snn.advance(45_000)
        sptc = snn.recorded()
        sptc = sptc[sptc["population"] == snn.populations.index("SPTC")]
        assert snn.spike_counts()["SPTC"] == 10 and set(sptc["t_us"]) == {39_800}
        return sorted(sptc["neuron"].tolist())

    first = kept(4)
    assert len(set(first)) == 10 and first != list(range(10))  # ten macropixels, not the first ten events
    assert kept(4) == first and kept(5) != first
