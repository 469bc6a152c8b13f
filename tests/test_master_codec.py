"""The writers of the messages sent every step (NETWORK_ACTIVITY with numpy, MOTOR and ROBOT_STATE with one
struct): the bytes of lcm-gen's encoder for any field types the roles or a user may give, and the generated
encoder's named errors where a value does not fit."""

from __future__ import annotations

import numpy as np
import pytest

import gapfinder
import lcm_vectors
from cosim import lcm_codec
from cosim.lcm_codec import EncodeError

ARRAYS = ("spike_count", "spike_population", "spike_neuron", "spike_dt_us")
WIRE_RANGE = {"spike_count": 31, "spike_population": 15, "spike_neuron": 31, "spike_dt_us": 31}


def _message(rng: np.random.Generator, n: int, m: int, dtypes: dict[str, type]) -> gapfinder.network_activity_t:
    msg = gapfinder.network_activity_t()
    msg.utime_start, msg.utime_end, msg.seq = (int(v) for v in rng.integers(-2**62, 2**62, 3))
    msg.num_populations, msg.num_spikes = n, m
    msg.population = [f"P{i}" + "é" * int(rng.integers(0, 3)) for i in range(n)]
    for name in ARRAYS:
        info = np.iinfo(dtypes[name])
        lo, hi = max(info.min, -2**WIRE_RANGE[name]), min(info.max, 2**WIRE_RANGE[name] - 1)
        setattr(msg, name, rng.integers(lo, hi, n if name == "spike_count" else m, endpoint=True).astype(dtypes[name]))
    return msg


def _as_lists(msg: gapfinder.network_activity_t) -> gapfinder.network_activity_t:
    out = gapfinder.network_activity_t()
    for name in msg.__slots__:
        value = getattr(msg, name)
        setattr(out, name, value.tolist() if isinstance(value, np.ndarray) else value)
    return out


@pytest.mark.parametrize("n, m", [(0, 0), (1, 0), (11, 18), (12, 2740), (3, 40000)])
@pytest.mark.parametrize("dtypes", [
    {"spike_count": np.int64, "spike_population": np.int32, "spike_neuron": np.int32, "spike_dt_us": np.int64},
    {"spike_count": np.uint32, "spike_population": np.int16, "spike_neuron": np.uint16, "spike_dt_us": np.int32},
], ids=["brain-node", "narrow"])
def test_numpy_arrays_give_the_bytes_of_the_lcm_gen_encoder(n, m, dtypes):
    msg = _message(np.random.default_rng(n * 7 + m), n, m, dtypes)
    reference = _as_lists(msg).encode()
    assert lcm_codec.encode(msg) == reference
    assert lcm_codec.encode(_as_lists(msg)) == reference  # lists (the generated class's own form) too
    back = lcm_codec.decode(gapfinder.network_activity_t, reference)
    assert list(back.spike_count) == msg.spike_count.tolist() and list(back.spike_dt_us) == msg.spike_dt_us.tolist()


def test_the_vectors_with_numpy_arrays():
    for vector in lcm_vectors.load_all():
        if vector.type_name != "network_activity_t":
            continue
        msg = lcm_vectors.build(gapfinder.network_activity_t, vector.values)
        for name in ARRAYS:
            setattr(msg, name, np.array(getattr(msg, name), np.int64))
        assert lcm_codec.encode(msg) == vector.data, vector.name


@pytest.mark.parametrize("spikes", [6, 1000], ids=["packed", "converted"])
@pytest.mark.parametrize("field, value, wire", [
    ("spike_count", 2**31, "int32_t"), ("spike_population", 40000, "int16_t"), ("spike_dt_us", -2**31 - 1, "int32_t"),
])
def test_a_value_out_of_range_names_the_field(field, value, wire, spikes):
    dtypes = {"spike_count": np.int64, "spike_population": np.int32, "spike_neuron": np.int32, "spike_dt_us": np.int64}
    msg = _message(np.random.default_rng(1), 4, spikes, dtypes)
    array = getattr(msg, field)
    array[2] = value
    with pytest.raises(EncodeError, match=rf"network_activity_t.{field} cannot be encoded as {wire} \(got {value}\)"):
        lcm_codec.encode(msg)


def test_arrays_that_disagree_with_their_counts_are_refused():
    dtypes = {"spike_count": np.int64, "spike_population": np.int32, "spike_neuron": np.int32, "spike_dt_us": np.int64}
    msg = _message(np.random.default_rng(2), 4, 6, dtypes)
    msg.spike_neuron = msg.spike_neuron[:5]
    with pytest.raises(EncodeError, match="spike_neuron has 5 elements but num_spikes = 6"):
        lcm_codec.encode(msg)
    msg = _message(np.random.default_rng(2), 4, 6, dtypes)
    msg.spike_dt_us = msg.spike_dt_us.astype(np.float64)
    with pytest.raises(EncodeError, match="spike_dt_us cannot be encoded as int32_t"):
        lcm_codec.encode(msg)


@pytest.mark.parametrize("lcm_type", [gapfinder.motor_command_t, gapfinder.robot_state_t])
def test_scalar_messages_give_the_bytes_of_the_lcm_gen_encoder(lcm_type):
    rng = np.random.default_rng(7)
    bits = {"int8_t": 7, "int16_t": 15, "int32_t": 31, "int64_t": 63}
    assert lcm_type in lcm_codec._WRITERS
    for _ in range(200):
        msg = lcm_type()
        for name, typename in zip(lcm_type.__slots__, lcm_type.__typenames__):
            if typename in bits:
                value = int(rng.integers(-2**bits[typename], 2**bits[typename] - 1, endpoint=True))
            elif typename == "boolean":
                value = bool(rng.integers(0, 2))
            else:
                value = float(rng.choice([rng.normal(), np.inf, -0.0, np.nan, 1e308]))
            setattr(msg, name, value)
        assert lcm_codec.encode(msg) == msg.encode()
    msg.utime = 2**63
    with pytest.raises(EncodeError, match=rf"{lcm_type.__name__}.utime cannot be encoded as int64_t"):
        lcm_codec.encode(msg)
