"""State image, seeds, the stepwise reference path, bad configuration values and bad events; the C test
program (which also runs under the sanitizers)."""

from __future__ import annotations

import gc
import subprocess
import sys

import numpy as np
import pytest

from cosim import paths
from cosim.errors import UserError
from cosim.snn import Snn, SnnError, events, parameters

from test_snn_network import feed, grating_events

EV = grating_events(0, 1_500_000)


def run(snn: Snn, t_end: int) -> np.ndarray:
    snn.record(2_000_000)
    feed(snn, EV, t_end)
    return snn.recorded()


def test_save_restore_continues_bit_identically():
    a = Snn(seed=9)
    run(a, 700_000)
    a.push_events(EV[(EV["t_us"] >= 700_000) & (EV["t_us"] < 720_000)])  # pending input is state too
    image = a.save_state()
    b = Snn(seed=123)  # another seed: everything comes from the image
    b.load_state(image)
    assert b.save_state() == image
    b.advance(720_000)
    a.advance(720_000)
    sa, sb = run(a, 1_400_000), run(b, 1_400_000)
    assert len(sa) > 10_000 and np.array_equal(sa, sb)
    assert a.save_state() == b.save_state()
    assert a.outputs() == b.outputs()


def test_seeds():
    same = [run(Snn(seed=4), 1_000_000) for _ in range(2)]
    other = run(Snn(seed=5), 1_000_000)
    assert np.array_equal(same[0], same[1])
    assert not np.array_equal(same[0], other)


def test_work_skipping_gives_the_stepwise_spikes():
    fast = run(Snn(seed=6), 1_500_000)
    plain = run(Snn(seed=6, stepwise=1), 1_500_000)
    exact_followers = run(Snn(seed=6, quiet_tolerance=0), 1_500_000)
    assert len(plain) > 100_000
    assert np.array_equal(fast, plain) and np.array_equal(exact_followers, plain)


@pytest.mark.parametrize("profile, params", [
    ("A", {}),
    ("P", {"tde_t_ref": 0.5, "sptc_t_ref": 0, "int_t_ref": 0, "wta_t_ref": 0}),  # no refractory wheel
    ("P", {"tde_t_ref": 10, "mot_t_ref": 8, "wta_t_ref": 7}),  # refractory beyond the wheel
    ("P", {"sptc_tau_syn_in": 3, "int_tau_syn_ex": 20, "tau_fac": 5}),  # no single-current prediction
])
def test_work_skipping_gives_the_stepwise_spikes_in_other_configurations(profile, params):
    fast = run(Snn(profile=profile, seed=8, **params), 500_000)
    plain = run(Snn(profile=profile, seed=8, stepwise=1, **params), 500_000)
    assert len(plain) > 1_500
    assert np.array_equal(fast, plain)


def test_work_skipping_gives_the_stepwise_spikes_in_the_spinnaker_network():
    rng = np.random.default_rng(3)
    ev = events(rng.integers(0, 128, 40_000), rng.integers(0, 128, 40_000),
                np.sort(rng.integers(0, 400_000, 40_000)), rng.integers(0, 2, 40_000))
    records = []
    for stepwise in (0, 1):
        snn = Snn(network="spinnaker", seed=4, stepwise=stepwise)
        snn.record(2_000_000)
        feed(snn, ev, 400_000)
        records.append(snn.recorded())
    assert len(records[1]) > 5_000
    assert np.array_equal(records[0], records[1])


def test_parameter_table():
    params = {p.name: p for p in parameters()}
    for name, unit in (("tau_fac", "ms"), ("n_connect", "1"), ("poisson_rate", "Hz"), ("velocity_gain", "s"),
                       ("angular_speed", "rad/s"), ("turn_velocity", "m/s"), ("max_velocity", "m/s"),
                       ("turn_hold", "ms"), ("event_capacity", "1"), ("sptc_C_m", "pF"), ("w_mot_sptc", "pA")):
        assert params[name].unit == unit and params[name].description
    assert params["n_connect"].is_integer and not params["tau_fac"].is_integer


@pytest.mark.parametrize("name, value, words", [
    ("n_connect", 7, ["n_connect", "7"]),
    ("n_connect", 2.5, ["n_connect", "integer", "2.5"]),
    ("tau_fac", -1, ["tau_fac must be in [0.001, 1000000] ms (got -1)"]),
    ("event_capacity", 1e7, ["event_capacity must be in [16, 1048576] (got 10000000)"]),  # limits in full, no unit "1"
    ("poisson_rate", float("nan"), ["poisson_rate", "nan"]),
    ("no_such_parameter", 1, ["no_such_parameter"]),
    ("wta_t_ref", 0.25, ["wta_t_ref", "0.1 ms", "0.25"]),
    ("sptc_V_reset", -59, ["sptc_V_reset", "threshold", "-59"]),
    ("mot_chain_offset", 40, ["mot_chain_offset", "102"]),
])
def test_bad_configuration_values_are_rejected(name, value, words):
    with pytest.raises(SnnError) as err:
        Snn(**{name: value})
    assert all(w in str(err.value) for w in words), str(err.value)


def test_a_refused_configuration_leaves_nothing_to_clean_up():
    """The instance that __init__ refused is collected without an error of its own (it printed a traceback)."""
    unraisable = []
    hook, sys.unraisablehook = sys.unraisablehook, unraisable.append
    try:
        for bad in ({"profile": "X"}, {"event_capacity": -1}):
            with pytest.raises((UserError, SnnError)):
                Snn(**bad)
            gc.collect()
    finally:
        sys.unraisablehook = hook
    assert unraisable == []


@pytest.mark.parametrize("field, value, words", [
    ("x", 128, ["x", "128"]), ("x", -1, ["x", "-1"]), ("y", 40, ["y", "40"]),
    ("polarity", 2, ["polarity", "2"]), ("t_us", 999, ["t_us", "999"]),
])
def test_bad_events_are_rejected_and_nothing_is_queued(field, value, words):
    reference = Snn(seed=2)
    reference.advance(1000)
    expected = run(reference, 300_000)
    snn = Snn(seed=2)
    snn.advance(1000)
    bad = events([3, 5], [4, 6], [2000, 2000])
    bad[1][field] = value
    with pytest.raises(SnnError) as err:
        snn.push_events(bad)
    assert all(w in str(err.value) for w in words), str(err.value)
    assert np.array_equal(run(snn, 300_000), expected)  # the good event of the batch was not queued either


def test_event_capacity_and_time():
    snn = Snn(event_capacity=16)
    snn.push_events(events(range(10), [0] * 10, [0] * 10))
    with pytest.raises(SnnError, match="event_capacity 16"):
        snn.push_events(events(range(10), [0] * 10, [0] * 10))
    snn.advance(10_000)
    with pytest.raises(SnnError, match="t_us"):
        snn.advance(5_000)


def test_bad_state_images_are_rejected():
    snn = Snn(seed=1)
    snn.advance(100_000)
    image = bytearray(snn.save_state())
    before = snn.save_state()
    with pytest.raises(SnnError, match="size"):
        snn.load_state(bytes(image[:-1]))
    corrupt = bytearray(image)
    corrupt[0] ^= 0xFF
    with pytest.raises(SnnError, match="not a valid state"):
        snn.load_state(bytes(corrupt))
    with pytest.raises(SnnError, match="not a valid state"):
        Snn(seed=1, n_connect=3).load_state(bytes(image))  # another configuration
    assert snn.save_state() == before


def test_c_test_program(build_dir):
    program = paths.built("controller_c/snn_test")
    proc = subprocess.run([str(program), "all"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "checks passed" in proc.stdout


def test_byte_loop_state_image_is_the_memcpy_image(build_dir, tmp_path):
    """The image path of big-endian hosts, built here with GF_STATE_BYTE_LOOP, passes the C tests and writes the
    same bytes as the memcpy path of little-endian hosts."""
    fast, portable = paths.built("controller_c/snn_test"), paths.built("controller_c/snn_test_byte_loop")
    proc = subprocess.run([str(portable), "all"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "checks passed" in proc.stdout, proc.stderr
    for program in (fast, portable):
        subprocess.run([str(program), "image", str(tmp_path / program.name)], check=True, timeout=120)
    image = (tmp_path / fast.name).read_bytes()
    assert len(image) == 705_218 and image[:4] == b"GFSN"
    assert (tmp_path / portable.name).read_bytes() == image
