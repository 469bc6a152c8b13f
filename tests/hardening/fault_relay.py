"""A relay node that injects the faults the delay line itself does not make: duplicated packets, reordered
packets and delay spikes (loss is the relay's own, --loss). A drop-in for cosim.nodes.relay in a distributed set
driven by `cosim run --mode distributed --attach`; used by tests/test_hardening_faults.py.

    python tests/hardening/fault_relay.py --config FILE --lcm-url URL [--run-id ID]
        [--duplicate-every N] [--spike-every N --spike-ms MS] [--reorder-every N]

Faults are deterministic (counted per link, no random draw), so a test knows exactly what was injected:
- duplicate: every Nth released message of each link is published twice;
- spike: every Nth sensor packet gets MS more delay on admission (the line keeps its order, so the packets
  behind it wait: head-of-line blocking, as a stalled link does); "spiked_released" counts those released before
  the end;
- reorder: every Nth time two or more sensor packets are released together, the first two are published in
  swapped order (a spike makes such bunches).
What was injected is part of the node's STOP report ("faults") and printed to standard error at the end.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from cosim import channels  # noqa: E402
from cosim.config import RunConfig  # noqa: E402
from cosim.lcm_bus import Bus  # noqa: E402
from cosim.lockstep import Part  # noqa: E402
from cosim.nodes import serve  # noqa: E402
from cosim.relay import Link, Relay, RelayNode  # noqa: E402


class Faults:
    def __init__(self, duplicate_every: int, spike_every: int, spike_us: int, reorder_every: int) -> None:
        self.duplicate_every, self.spike_every, self.spike_us = duplicate_every, spike_every, spike_us
        self.reorder_every = reorder_every
        self.injected = {"duplicated": {"sensor": 0, "motor": 0}, "spiked": 0, "spiked_released": 0, "reordered": 0}
        self._spiked: set[int] = set()  # seq of the spiked packets on the line
        self._released = {"sensor": 0, "motor": 0}
        self._admitted = 0
        self._bunches = 0

    def spike(self, link: Link) -> None:
        """Wrap the sensor link's admission: every Nth packet carries spike_us more delay."""
        admit = link.admit

        def admit_with_spike(utime_us: int, events: int, message: object) -> int | None:
            self._admitted += 1
            if self.spike_every and self._admitted % self.spike_every == 0:
                self.injected["spiked"] += 1
                self._spiked.add(message.seq)
                return admit(utime_us + self.spike_us, events, message)
            return admit(utime_us, events, message)

        link.admit = admit_with_spike  # type: ignore[method-assign]

    def release(self, name: str, due: list) -> list:
        """The (release, message) pairs of one release call as they are published: reordered, duplicated."""
        if name == "sensor" and len(due) >= 2 and self.reorder_every:
            self._bunches += 1
            if self._bunches % self.reorder_every == 0:
                due = [due[1], due[0], *due[2:]]
                self.injected["reordered"] += 1
        out = []
        for item in due:
            if name == "sensor" and item[1].seq in self._spiked:
                self._spiked.discard(item[1].seq)
                self.injected["spiked_released"] += 1
            out.append(item)
            self._released[name] += 1
            if self.duplicate_every and self._released[name] % self.duplicate_every == 0:
                out.append(item)
                self.injected["duplicated"][name] += 1
        return out


class FaultyRelayNode(RelayNode):
    def __init__(self, bus: Bus, relay: Relay, faults: Faults) -> None:
        super().__init__(bus, relay)
        self.faults = faults
        faults.spike(relay.sensor)

    def release(self, before_us: int) -> int:
        sent = 0
        for name, link, channel in (("sensor", self.relay.sensor, channels.EVENTS_DELAYED),
                                    ("motor", self.relay.motor, channels.MOTOR_DELAYED)):
            for release, message in self.faults.release(name, link.due(before_us)):
                message.utime = release
                self.bus.publish(channel, message)
                sent += 1
        return sent


def builder(faults: Faults):
    def build(bus: Bus, config: RunConfig) -> serve.Role:
        relay = Relay(config.relay)
        node = FaultyRelayNode(bus, relay, faults)

        def release(_step: int, _t0: int, t1: int) -> None:
            node.release(t1)

        return serve.Role([Part("relay.motor", release), Part("relay.sensor", release)], {},
                          lambda: {"relay": relay.stats(), "faults": faults.injected})

    return build


def main() -> int:
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--duplicate-every", type=int, default=0)
    parser.add_argument("--spike-every", type=int, default=0)
    parser.add_argument("--spike-ms", type=float, default=0.0)
    parser.add_argument("--reorder-every", type=int, default=0)
    ours, rest = parser.parse_known_args()
    faults = Faults(ours.duplicate_every, ours.spike_every, round(ours.spike_ms * 1000), ours.reorder_every)
    code = serve.main("relay", __doc__, builder(faults), rest)
    print(f"fault relay: injected {faults.injected}", file=sys.stderr, flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
