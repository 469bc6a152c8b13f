"""A receiving wrapper around lcm.LCM that never lets a bad packet stop a node.

`Bus.subscribe(channel, message_type, handler)` decodes every packet of the channel with the validated codec.
A malformed packet (truncated, another type's fingerprint, counts that disagree with the payload) is counted
per channel, logged once per channel with the channel name, and dropped; the bus keeps receiving. For types with
a `seq` field the sequence is followed (ChannelStats): a lost packet breaks a deterministic run, a duplicated or
foreign one is counted and dropped, a late one (reordered) is counted and delivered.

Every subscription of a bus made here queues up to QUEUE_CAPACITY messages. LCM's udpm provider reads the socket
in a thread of its own (C, no Python lock), so the kernel's receive buffer does not overflow while Python is busy,
but it drops a message when the subscription's queue is full, and LCM's default queue is 30 messages: 0.15 s of a
5 ms step on a process starved of CPU.
"""

from __future__ import annotations

import argparse
import ipaddress
import logging
import os
import re
import select
import time
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any, Callable

import lcm

from cosim import lcm_codec
from cosim.errors import UserError

# Multicast on the loopback only (ttl=0 keeps packets on the host) with a receive buffer big enough for bursts
# of event packets (the kernel's rmem_max must allow it; 4 MiB here).
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
URL_ENV = "LCM_DEFAULT_URL"
PROVIDERS = ("udpm", "memq", "file", "tcpq", "mpudpm")
UDPM_OPTIONS = {"ttl": (0, 255), "recv_buf_size": (1, 2**31 - 1)}  # liblcm ignores any other (with a warning)
# messages one subscription holds until the process handles them: 10 s at one message per 5 ms step (the time after
# which a node leaves a silent run), at most ~40 MB of the largest event packets
QUEUE_CAPACITY = 2000
# a sequence number this far beyond the highest one seen is not the sender's (a foreign process), not a gap
SEQ_WINDOW = 100_000
# a relayed packet can reach a process before the packet it relays: two senders, and the kernel does not order
# them (a preempted softirq delivers one socket's copy late); this far beyond its source (5 s of frames) it is foreign
SOURCE_LEAD = 1000

log = logging.getLogger("cosim.lcm")


def decode_counted(decode: Callable[[bytes], Any], stats: "ChannelStats", channel: str, data: bytes) -> Any:
    """The message of a packet, or None for a malformed one: counted by kind, logged once per channel."""
    try:
        return decode(data)
    except lcm_codec.DecodeError as err:
        if stats.malformed == 0:
            log.warning("LCM channel %s: dropped a malformed packet (%s); further ones are only counted", channel, err)
        stats.note_malformed(err.kind)
        return None


def check_url(url: str, option: str = "--lcm-url") -> str:
    """An LCM URL that liblcm takes as meant: for a bad one it prints a line of its own and fails, a bad udpm
    option it only warns about and ignores."""
    provider, sep, rest = url.partition("://") if isinstance(url, str) else ("", "", "")
    if not sep or provider not in PROVIDERS:
        raise UserError(f"{option} must be an LCM URL PROVIDER://ADDRESS[?OPTIONS], PROVIDER one of "
                        f"{', '.join(PROVIDERS)} (got {url!r})")
    address, _, query = rest.partition("?")
    options = dict(pair.partition("=")[::2] for pair in query.split("&") if pair)
    if provider == "udpm":
        host, _, port = address.partition(":")
        try:
            multicast = not host or ipaddress.IPv4Address(host).is_multicast
        except ValueError:
            multicast = False
        if not multicast:
            raise UserError(f"{option} address must be an IPv4 multicast address, 224.0.0.0 to 239.255.255.255 "
                            f"(got {host!r} in {url!r})")
        if port and not (port.isdigit() and 1 <= int(port) <= 65535):
            raise UserError(f"{option} port must be within 1..65535 (got {port!r} in {url!r})")
        for name, value in options.items():
            if name not in UDPM_OPTIONS:
                raise UserError(f"{option} option must be one of {', '.join(UDPM_OPTIONS)} (got {name!r} in {url!r})")
            lo, hi = UDPM_OPTIONS[name]
            if not (value.isdigit() and lo <= int(value) <= hi):
                raise UserError(f"{option} option {name} must be an integer within {lo}..{hi} (got {value!r} in "
                                f"{url!r})")
    elif provider == "file" and options.get("mode", "r") == "r" and not os.path.isfile(address):
        raise UserError(f"{option} file to read must be an existing LCM log (got {address!r} in {url!r})")
    return url


def resolve_url(url: str | None = None) -> str:
    """The LCM URL to use: an explicit one (--lcm-url), else $LCM_DEFAULT_URL, else DEFAULT_URL."""
    if url:
        return check_url(url)
    if os.environ.get(URL_ENV):
        return check_url(os.environ[URL_ENV], f"${URL_ENV}")
    return DEFAULT_URL


def check_shared(url: str, option: str = "--lcm-url") -> str:
    """A URL on which this process meets others (memq:// is a queue inside one process: nothing would arrive)."""
    if url.startswith("memq://"):
        raise UserError(f"{option} must reach other processes, as udpm:// does; memq:// is a queue inside this one "
                        f"(got {url!r})")
    return url


def check_channels(pattern: str, option: str = "--channels") -> str:
    """A channel pattern LCM can subscribe with: a non-empty regular expression (LCM's are PCRE, as Python's)."""
    try:
        re.compile(pattern)
    except re.error as err:
        raise UserError(f"{option} must be a regular expression (got {pattern!r}: {err})") from None
    if not pattern:
        raise UserError(f"{option} must be a regular expression of channel names (got '')")
    return pattern


def add_url_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--lcm-url", metavar="URL", default=None,
                        help=f"LCM URL (default: ${URL_ENV} or {DEFAULT_URL})")


class _LCM(lcm.LCM):
    """lcm.LCM whose subscriptions queue QUEUE_CAPACITY messages instead of LCM's 30."""

    def subscribe(self, channel: str, handler: Callable[[str, bytes], None]) -> lcm.LCMSubscription:
        subscription = super().subscribe(channel, handler)
        subscription.set_queue_capacity(QUEUE_CAPACITY)
        return subscription


def open_lcm(url: str | None = None) -> lcm.LCM:
    """An lcm.LCM on the resolved URL, with an error that says what to do when the provider cannot start."""
    url = resolve_url(url)
    try:
        return _LCM(url)
    except (RuntimeError, OSError) as err:
        hint = (" (udpm needs a multicast route: run inside `python -m cosim.netns`, or add one with "
                "`ip route add 224.0.0.0/4 dev lo`)") if url.startswith("udpm") else ""
        raise UserError(f"cannot open LCM URL {url!r}: {err}{hint}") from None


@dataclass
class ChannelStats:
    """What one subscription has seen of its channel; for messages with a sequence number, what arrived how.

    received: packets decoded (all of them, duplicates and foreign ones too); last_seq: the highest sequence number
    delivered; lost: numbers below it that have not arrived (a late arrival takes its number back out); seq_gaps:
    forward jumps; reordered: arrivals below the highest number that fill a gap (delivered); duplicates: numbers
    delivered before (dropped); foreign: numbers the sender cannot have sent (dropped): more than SOURCE_LEAD
    beyond what `source` has sent (a relayed channel: its messages are the source channel's), or more than
    SEQ_WINDOW beyond the highest.
    """

    received: int = 0
    malformed: int = 0
    seq_gaps: int = 0
    lost: int = 0
    duplicates: int = 0
    reordered: int = 0
    foreign: int = 0
    last_seq: int | None = None
    source: ChannelStats | None = field(default=None, repr=False)
    malformed_by_kind: dict[str, int] = field(default_factory=dict)
    _holes: list[list[int]] = field(default_factory=list, repr=False)  # [first, end) of the missing numbers, ascending

    def note_malformed(self, kind: str) -> None:
        self.malformed += 1
        self.malformed_by_kind[kind] = self.malformed_by_kind.get(kind, 0) + 1

    def note_seq(self, seq: int) -> bool:
        """Follow one arrival; True if it is to be delivered (new or late), False if dropped (duplicate, foreign)."""
        source, last = self.source, self.last_seq
        if (source is not None and seq - (-1 if source.last_seq is None else source.last_seq) > SOURCE_LEAD) or \
                (last is not None and seq - last > SEQ_WINDOW):
            self.foreign += 1
            return False
        if last is None or seq > last:
            if last is not None and seq > last + 1:
                self._holes.append([last + 1, seq])
                self.seq_gaps += 1
                self.lost += seq - last - 1
            self.last_seq = seq
            return True
        holes = self._holes
        i = bisect_right(holes, seq, key=lambda hole: hole[0]) - 1
        if i < 0 or seq >= holes[i][1]:
            self.duplicates += 1
            return False
        first, end = holes[i]
        if end - first == 1:
            del holes[i]
        elif seq == first:
            holes[i][0] = seq + 1
        elif seq == end - 1:
            holes[i][1] = seq
        else:
            holes[i][1] = seq
            holes.insert(i + 1, [seq + 1, end])
        self.lost -= 1
        self.reordered += 1
        return True

    def figures(self) -> dict[str, int]:
        return {"received": self.received, "duplicates": self.duplicates, "reordered": self.reordered,
                "lost": self.lost, "foreign": self.foreign, "malformed": self.malformed, "last_seq": self.last_seq}


Handler = Callable[[str, Any], None]


class Bus:
    """One LCM instance with validated subscriptions. Use as a context manager or call close()."""

    def __init__(self, url: str | None = None) -> None:
        self.url = resolve_url(url)
        self.lcm = open_lcm(self.url)
        self.stats: dict[str, ChannelStats] = {}
        self._subscriptions: list[lcm.LCMSubscription] = []

    def subscribe(self, channel: str, message_type: type, handler: Handler, source: str | None = None,
                  first_seq: int | None = None) -> ChannelStats:
        """Deliver decoded `message_type` messages of `channel` (exact name) to handler(channel, message).
        source: the channel whose messages this one relays (subscribed to first): a sequence number far beyond what
        it has sent is foreign. first_seq: the sender's first sequence number, for a subscription made before the sender
        starts (missing first packets are lost); None: whatever arrives first."""
        decode, stats, accept = self._channel(channel, message_type, handler, source, first_seq)

        def on_packet(received_channel: str, data: bytes) -> None:
            msg = decode_counted(decode, stats, received_channel, data)
            if msg is not None:
                accept(received_channel, msg)

        # LCM anchors the channel expression (^...$), so "EVENTS" does not also catch "EVENTS_DELAYED".
        self._subscriptions.append(self.lcm.subscribe(channel, on_packet))
        return stats

    def _channel(self, channel: str, message_type: type, handler: Handler, source: str | None,
                 first_seq: int | None) -> tuple[Callable[[bytes], Any], ChannelStats, Handler]:
        """What a subscription of `channel` needs: the decoder of its type, its counters (shared by every
        subscription of the channel) and accept(channel, message), which counts a decoded message, drops it if its
        sequence number says duplicate or foreign, and hands it on to `handler`."""
        decode = lcm_codec.decoder_for(message_type)
        stats = self.stats.setdefault(channel, ChannelStats(last_seq=None if first_seq is None else first_seq - 1))
        if source is not None:
            stats.source = self.stats[source]
        has_seq = message_type is lcm_codec.EventPacket or "seq" in getattr(message_type, "__slots__", ())

        def accept(received_channel: str, msg: Any) -> None:
            stats.received += 1
            if has_seq and not stats.note_seq(msg.seq):
                return
            handler(received_channel, msg)

        return decode, stats, accept

    def subscribe_raw(self, handler: Callable[[str, bytes], None]) -> None:
        """Every packet of every channel, undecoded, to handler(channel, data) (a recorder's log)."""
        self._subscriptions.append(self.lcm.subscribe(".*", handler))

    def publish(self, channel: str, msg: Any) -> None:
        self.lcm.publish(channel, lcm_codec.encode(msg))

    def handle(self, timeout_s: float) -> bool:
        """Dispatch at most one packet; False if none arrived within timeout_s."""
        return self.lcm.handle_timeout(max(0, int(timeout_s * 1000))) > 0

    def handle_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Dispatch packets until done() is true (returns True) or timeout_s passes (returns False)."""
        deadline = time.monotonic() + timeout_s
        while not done():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.handle(min(left, 0.1))
        return True

    def drain(self) -> int:
        """Dispatch every packet already waiting, without blocking; returns how many."""
        handled = 0
        while select.select([self.lcm.fileno()], [], [], 0)[0]:
            self.lcm.handle()
            handled += 1
        return handled

    def close(self) -> None:
        for sub in self._subscriptions:
            self.lcm.unsubscribe(sub)
        self._subscriptions.clear()

    def __enter__(self) -> "Bus":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

