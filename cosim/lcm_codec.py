"""Encoding and validated decoding of the LCM contract.

Two paths:
- event packets (the only large, frequent message) use numpy: `EventPacket`, `encode_event_packet`,
  `decode_event_packet`; the bytes are identical to those of the lcm-gen class `gapfinder.event_packet_t`;
- every type, including the event packet, can go through `decode(lcm_type, data)`: the layout is checked against
  the generated class's field table first, then the generated decoder runs on bytes known to be well formed.
`encode` gives the bytes of the generated classes' own encoders; the types sent every step are written without
them: those of scalar fields only with one struct, network_activity_t with its arrays (numpy arrays or sequences)
packed whole. Where a value does not fit, the generated encoder's path names the field.

Malformed input never escapes as a struct.error, IndexError or MemoryError: it raises one of the DecodeError
subclasses below, whose message names the type, the field and the sizes involved.
"""

from __future__ import annotations

import operator
import struct
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable

import numpy as np

import gapfinder


class DecodeError(ValueError):
    """Bytes that are not a valid message of the expected type. `kind` names the defect in one word."""

    kind = "malformed"


class FingerprintMismatch(DecodeError):
    kind = "fingerprint"


class TruncatedPacket(DecodeError):
    kind = "truncated"


class CountMismatch(DecodeError):
    """A count field is negative or disagrees with the number of bytes present for the arrays it sizes."""

    kind = "count"


class EncodeError(ValueError):
    """A message whose fields cannot be encoded as the contract says (wrong lengths, values out of range)."""


ALL_TYPES: tuple[type, ...] = (
    gapfinder.event_packet_t,
    gapfinder.motor_command_t,
    gapfinder.robot_state_t,
    gapfinder.network_activity_t,
    gapfinder.step_request_t,
    gapfinder.step_ack_t,
    gapfinder.run_metadata_t,
)
_BY_FINGERPRINT = {t._get_packed_fingerprint(): t for t in ALL_TYPES}


def type_of(data: bytes) -> type | None:
    """The contract type whose fingerprint opens `data`, or None."""
    return _BY_FINGERPRINT.get(bytes(data[:8]))


def _check_fingerprint(lcm_type: type, data: bytes) -> None:
    if len(data) < 8:
        raise TruncatedPacket(f"{lcm_type.__name__}: {len(data)} bytes, shorter than the 8-byte fingerprint")
    head = bytes(data[:8])
    if head != lcm_type._get_packed_fingerprint():
        other = _BY_FINGERPRINT.get(head)
        what = f"a {other.__name__}" if other else f"unknown fingerprint 0x{head.hex()}"
        raise FingerprintMismatch(f"expected {lcm_type.__name__}, got {what}")


# ---------------------------------------------------------------------------------------------------------------
# Layout check for any generated type, driven by its __slots__ / __typenames__ / __dimensions__ tables.

_PRIMITIVES = {  # LCM type -> (struct code, numpy big-endian dtype)
    "int8_t": ("b", ">i1"), "int16_t": ("h", ">i2"), "int32_t": ("i", ">i4"), "int64_t": ("q", ">i8"),
    "byte": ("B", ">u1"), "boolean": ("b", ">i1"), "float": ("f", ">f4"), "double": ("d", ">f8"),
}


@dataclass(frozen=True)
class _Field:
    name: str
    typename: str
    dimension: str | int | None  # None: scalar; str: name of the count field; int: fixed length


def _fields(lcm_type: type) -> tuple[_Field, ...]:
    out = []
    for name, typename, dims in zip(lcm_type.__slots__, lcm_type.__typenames__, lcm_type.__dimensions__):
        if typename not in _PRIMITIVES and typename != "string":
            raise TypeError(f"{lcm_type.__name__}.{name}: nested type {typename} is not supported by the codec")
        if dims is not None and len(dims) != 1:
            raise TypeError(f"{lcm_type.__name__}.{name}: only one-dimensional arrays are supported")
        dim = None if dims is None else (int(dims[0]) if str(dims[0]).isdigit() else dims[0])
        out.append(_Field(name, typename, dim))
    return tuple(out)


_FIELDS = {t: _fields(t) for t in ALL_TYPES}


def check_layout(lcm_type: type, data: bytes) -> None:
    """Raise a DecodeError unless `data` is exactly one well-formed `lcm_type` message."""
    _check_fingerprint(lcm_type, data)
    name = lcm_type.__name__
    size = len(data)
    pos = 8
    scalars: dict[str, int] = {}

    def read_string(what: str) -> None:
        nonlocal pos
        if pos + 4 > size:
            raise TruncatedPacket(f"{name}.{what}: packet ends at byte {size} inside the string length")
        (length,) = struct.unpack_from(">I", data, pos)
        if length < 1 or pos + 4 + length > size:
            raise TruncatedPacket(f"{name}.{what}: string of {length} bytes at byte {pos + 4}, packet has {size}")
        if data[pos + 4 + length - 1] != 0:
            raise DecodeError(f"{name}.{what}: string is not NUL-terminated")
        pos += 4 + length

    for f in _FIELDS[lcm_type]:
        if f.dimension is None:
            if f.typename == "string":
                read_string(f.name)
                continue
            code = _PRIMITIVES[f.typename][0]
            width = struct.calcsize(code)
            if pos + width > size:
                raise TruncatedPacket(f"{name}.{f.name}: packet ends at byte {size}, field needs {pos + width}")
            (scalars[f.name],) = struct.unpack_from(">" + code, data, pos)
            pos += width
            continue
        count = f.dimension if isinstance(f.dimension, int) else scalars[f.dimension]
        if count < 0:
            raise CountMismatch(f"{name}.{f.dimension} = {count} is negative")
        if f.typename == "string":
            for i in range(count):
                read_string(f"{f.name}[{i}]")
            continue
        need = count * struct.calcsize(_PRIMITIVES[f.typename][0])
        if pos + need > size:
            raise CountMismatch(f"{name}.{f.dimension} = {count} needs {need} bytes for {f.name}, "
                                f"{size - pos} remain (count larger than the arrays, or a truncated packet)")
        pos += need
    if pos != size:
        raise CountMismatch(f"{name}: {size - pos} bytes after the last field (a count smaller than the arrays?)")


def decode(lcm_type: type, data: bytes) -> Any:
    """A generated-class instance from `data`, after the layout check."""
    check_layout(lcm_type, data)
    return lcm_type.decode(bytes(data))


def _check_counts(msg: Any) -> None:
    lcm_type = type(msg)
    for f in _FIELDS[lcm_type]:
        if f.dimension is None:
            continue
        want = f.dimension if isinstance(f.dimension, int) else getattr(msg, f.dimension)
        have = len(getattr(msg, f.name))
        if have != want:
            raise EncodeError(f"{lcm_type.__name__}.{f.name} has {have} elements but "
                              f"{f.dimension} = {want}")


def encode(msg: Any) -> bytes:
    """Bytes of an EventPacket or of a generated-class instance, with counts checked against array lengths."""
    writer = _WRITERS.get(type(msg))
    if writer is not None:
        data = writer(msg)
        if data is not None:
            return data
    return _encode_generated(msg)


def _encode_generated(msg: Any) -> bytes:
    if type(msg) not in _FIELDS:
        raise EncodeError(f"{type(msg).__name__} is not a type of the gapfinder contract")
    _check_counts(msg)
    try:
        return msg.encode()
    except (struct.error, UnicodeEncodeError, TypeError, AttributeError) as err:
        raise EncodeError(_field_that_fails(msg) or f"{type(msg).__name__}: {err}") from None


def _field_that_fails(msg: Any) -> str | None:
    """Which field of a generated-class instance cannot be packed, and its value."""
    for f in _FIELDS[type(msg)]:
        value = getattr(msg, f.name)
        items = [value] if f.dimension is None else value.tolist() if isinstance(value, np.ndarray) else list(value)
        for item in items:
            try:
                if f.typename == "string":
                    item.encode("utf-8")
                else:
                    struct.pack(">" + _PRIMITIVES[f.typename][0], item)
            except (struct.error, UnicodeEncodeError, TypeError, AttributeError):
                return f"{type(msg).__name__}.{f.name} cannot be encoded as {f.typename} (got {item!r})"
    return None


# ---------------------------------------------------------------------------------------------------------------
# network_activity_t with numpy: the bytes of its lcm-gen encoder.

_ACTIVITY_FINGERPRINT = gapfinder.network_activity_t._get_packed_fingerprint()
_ACTIVITY_HEADER = struct.Struct(">8sqqqh")  # fingerprint, utime_start, utime_end, seq, num_populations
_PACKED_MAX = 256  # longer numpy arrays are converted by numpy, shorter ones (and sequences) packed by struct
# integer types whose every value a wire type holds: such arrays are converted by numpy at any length, unchecked
_HELD = {">i2": frozenset(map(np.dtype, (np.int8, np.uint8, np.int16))),
         ">i4": frozenset(map(np.dtype, (np.int8, np.uint8, np.int16, np.uint16, np.int32)))}
_SPIKE_WIRE = (">i2", ">i4", ">i4")  # spike_population, spike_neuron, spike_dt_us


@lru_cache(maxsize=64)
def _strings(names: tuple[str, ...]) -> bytes:
    """An LCM string array: per string its length with the NUL, the UTF-8 bytes, the NUL."""
    return b"".join(struct.pack(">I", len(raw) + 1) + raw + b"\0" for raw in (name.encode("utf-8") for name in names))


def _listed(values: Any) -> Any:
    return values.tolist() if type(values) is np.ndarray else values


def _held(values: Any, wire: str) -> bool:
    return type(values) is np.ndarray and values.dtype in _HELD[wire]


def _converted(values: Any, wire: str) -> bytes:
    """An integer array as the big-endian wire type, converted by numpy (its values checked unless its type is
    held by the wire type)."""
    values = np.asarray(values)
    if values.dtype not in _HELD[wire]:
        info = np.iinfo(wire)
        if values.dtype.kind not in "iu" or values.min() < info.min or values.max() > info.max:
            raise ValueError(f"values do not fit {wire}")
    return values.astype(wire).tobytes()


def _activity_bytes(msg: gapfinder.network_activity_t) -> bytes | None:
    """The message's bytes, or None when a field needs the generated encoder's checks (which name it). struct
    packs the values and checks each one's type and range as lcm-gen's encoder does; numpy converts spike lists
    longer than _PACKED_MAX, and spike arrays of types the wire types hold at any length."""
    try:
        n, m = msg.num_populations, msg.num_spikes
        names = tuple(msg.population)
        counts, population, neuron, dt = msg.spike_count, msg.spike_population, msg.spike_neuron, msg.spike_dt_us
        if not (len(names) == len(counts) == n and len(population) == len(neuron) == len(dt) == m):
            return None
        head = _ACTIVITY_HEADER.pack(_ACTIVITY_FINGERPRINT, msg.utime_start, msg.utime_end, msg.seq, n)
        spikes = (population, neuron, dt)
        if m > _PACKED_MAX or all(map(_held, spikes, _SPIKE_WIRE)):
            return b"".join((head, _strings(names), struct.pack(f">{n}ii", *_listed(counts), m),
                             *map(_converted, spikes, _SPIKE_WIRE)))
        return b"".join((head, _strings(names), struct.pack(f">{n}ii{m}h{m}i{m}i", *_listed(counts), m,
                                                            *_listed(population), *_listed(neuron), *_listed(dt))))
    except (struct.error, TypeError, ValueError, AttributeError):
        return None


def _scalar_writer(lcm_type: type) -> Callable[[Any], bytes | None] | None:
    """For a type of scalar numbers only: fingerprint and fields in one struct (None if it has other fields)."""
    fields = _FIELDS[lcm_type]
    if any(f.dimension is not None or f.typename == "string" for f in fields):
        return None
    layout = struct.Struct(">8s" + "".join(_PRIMITIVES[f.typename][0] for f in fields))
    values = operator.attrgetter(*(f.name for f in fields))
    fingerprint = lcm_type._get_packed_fingerprint()

    def write(msg: Any) -> bytes | None:
        try:
            return layout.pack(fingerprint, *values(msg))
        except (struct.error, AttributeError):
            return None

    return write


_WRITERS: dict[type, Callable[[Any], bytes | None]] = {
    t: w for t in ALL_TYPES for w in [_scalar_writer(t)] if w is not None}
_WRITERS[gapfinder.network_activity_t] = _activity_bytes


# ---------------------------------------------------------------------------------------------------------------
# Event packets with numpy.

_EVENT_FINGERPRINT = gapfinder.event_packet_t._get_packed_fingerprint()
_EVENT_HEADER = struct.Struct(">8sqqhhhii")  # fingerprint, utime, seq, sensor_id, width, height, count, dropped
EVENT_HEADER_BYTES = _EVENT_HEADER.size
EVENT_BYTES = 2 + 2 + 1 + 4  # x, y, polarity, dt_us
_EVENT_SCALARS = (("utime", "int64_t"), ("seq", "int64_t"), ("sensor_id", "int16_t"), ("width", "int16_t"),
                  ("height", "int16_t"), ("dropped", "int32_t"))
_EVENT_ARRAYS = (("x", np.int16, ">i2"), ("y", np.int16, ">i2"), ("polarity", np.int8, ">i1"),
                 ("dt_us", np.int32, ">i4"))
_EVENT_DTYPES = tuple(np.dtype(dtype) for _, dtype, _ in _EVENT_ARRAYS)
_event_arrays = operator.attrgetter(*(name for name, _, _ in _EVENT_ARRAYS))


def _empty(dtype: type) -> np.ndarray:
    return np.zeros(0, dtype)


@dataclass(eq=False)
class EventPacket:
    """One camera update as numpy arrays (native byte order); `count` is the length of the arrays."""

    utime: int
    seq: int
    sensor_id: int = 0
    width: int = 0
    height: int = 0
    dropped: int = 0
    x: np.ndarray = field(default_factory=lambda: _empty(np.int16))
    y: np.ndarray = field(default_factory=lambda: _empty(np.int16))
    polarity: np.ndarray = field(default_factory=lambda: _empty(np.int8))
    dt_us: np.ndarray = field(default_factory=lambda: _empty(np.int32))

    @property
    def count(self) -> int:
        return len(self.x)


def packet_bytes(count: int) -> int:
    """Wire size of an event packet with `count` events."""
    return EVENT_HEADER_BYTES + EVENT_BYTES * count


def _wire_array(packet: EventPacket, name: str, dtype: type, count: int) -> np.ndarray:
    values = getattr(packet, name)
    if type(values) is np.ndarray and values.dtype.type is dtype and values.shape == (count,):
        return values  # the packet's own type: nothing to check
    values = np.asarray(values)
    if values.ndim != 1 or len(values) != count:
        raise EncodeError(f"event_packet_t.{name} has shape {values.shape}, expected ({count},) like x")
    if values.dtype != dtype:
        if values.dtype.kind not in "iub":
            raise EncodeError(f"event_packet_t.{name} must hold integers (got dtype {values.dtype})")
        info = np.iinfo(dtype)
        if count and (values.min() < info.min or values.max() > info.max):
            bad = values[(values < info.min) | (values > info.max)][0]
            raise EncodeError(f"event_packet_t.{name} must be in [{info.min}, {info.max}] (got {bad})")
    return values


def encode_event_packet(packet: EventPacket) -> bytes:
    x, y, polarity, dt_us = _event_arrays(packet)
    count = len(x)
    if not (type(x) is type(y) is type(polarity) is type(dt_us) is np.ndarray and x.ndim == 1
            and (x.dtype, y.dtype, polarity.dtype, dt_us.dtype) == _EVENT_DTYPES
            and x.shape == y.shape == polarity.shape == dt_us.shape):  # other types: checked, then converted
        x, y, polarity, dt_us = (_wire_array(packet, name, dtype, count) for name, dtype, _ in _EVENT_ARRAYS)
    try:
        header = _EVENT_HEADER.pack(_EVENT_FINGERPRINT, packet.utime, packet.seq, packet.sensor_id,
                                    packet.width, packet.height, count, packet.dropped)
    except struct.error:
        for name, typename in _EVENT_SCALARS:
            try:
                struct.pack(">" + _PRIMITIVES[typename][0], getattr(packet, name))
            except struct.error:
                raise EncodeError(f"event_packet_t.{name} cannot be encoded as {typename} "
                                  f"(got {getattr(packet, name)!r})") from None
        raise EncodeError(f"event_packet_t.count = {count} does not fit int32") from None
    return b"".join((header, x.astype(">i2").tobytes(), y.astype(">i2").tobytes(),
                     polarity.astype(np.int8, copy=False).tobytes(), dt_us.astype(">i4").tobytes()))


_WRITERS[EventPacket] = encode_event_packet


def decode_event_packet(data: bytes) -> EventPacket:
    size = len(data)
    _check_fingerprint(gapfinder.event_packet_t, data)
    if size < EVENT_HEADER_BYTES:
        raise TruncatedPacket(f"event_packet_t: {size} bytes, shorter than the {EVENT_HEADER_BYTES}-byte header")
    _, utime, seq, sensor_id, width, height, count, dropped = _EVENT_HEADER.unpack_from(data, 0)
    if count < 0:
        raise CountMismatch(f"event_packet_t.count = {count} is negative")
    if packet_bytes(count) != size:
        raise CountMismatch(f"event_packet_t.count = {count} needs {packet_bytes(count)} bytes, packet has {size}")
    arrays = {}
    offset = EVENT_HEADER_BYTES
    for name, dtype, wire in _EVENT_ARRAYS:
        arrays[name] = np.frombuffer(data, wire, count, offset).astype(dtype)
        offset += count * np.dtype(wire).itemsize
    return EventPacket(utime, seq, sensor_id, width, height, dropped, **arrays)


def to_generated(packet: EventPacket) -> gapfinder.event_packet_t:
    """The lcm-gen class holding the same values (for tests and tools that want it)."""
    msg = gapfinder.event_packet_t()
    msg.utime, msg.seq, msg.sensor_id = packet.utime, packet.seq, packet.sensor_id
    msg.width, msg.height, msg.count, msg.dropped = packet.width, packet.height, packet.count, packet.dropped
    msg.x, msg.y = packet.x.tolist(), packet.y.tolist()
    msg.polarity, msg.dt_us = packet.polarity.tolist(), packet.dt_us.tolist()
    return msg


def decoder_for(message_type: type) -> Callable[[bytes], Any]:
    """The validated decoder for `message_type`: EventPacket (numpy) or one of the generated classes."""
    if message_type is EventPacket:
        return decode_event_packet
    if message_type not in _FIELDS:
        raise TypeError(f"{message_type.__name__} is not a type of the gapfinder contract")
    return lambda data: decode(message_type, data)
