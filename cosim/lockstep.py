"""The lockstep protocol over LCM: STEP_REQUEST from the master, STEP_ACK from every part of every node.

A run is a sequence of requests (gapfinder.step_request_t, all with the run's id):

    JOIN   (step -3)  repeated until every node has answered: the node has built its role and subscribed
    START  (step -1)  the state at t = 0: the brain's initial read-out, the world's first sample
    k >= 0            communication step k over [utime_start, utime_end)
    STOP   (step -2)  the end: every node answers with its final report and leaves the run
    FREE   (step -4)  instead of the steps: run free against the wall clock up to utime_end (real-time mode)

A step is one token passed along the loop. Each part of a node acts on step k once the master has requested it
and the acks it depends on are in; it publishes what it computed and then its STEP_ACK. LCM keeps the order of
one sender's messages, so an ack arriving means the data published before it has arrived too:

    part          acts on        after                          publishes
    brain         START          --                             MOTOR seq 0 (the read-out at t = 0)
    world         START          brain START                    ROBOT_STATE at 0 (holding MOTOR seq 0)
    relay.motor   k              brain k-1 (START for k = 0)     due MOTOR_DELAYED / EVENTS_DELAYED
    world         k              relay.motor k                  EVENTS, ROBOT_STATE
    relay.sensor  k              world k                        due EVENTS_DELAYED / MOTOR_DELAYED
    brain         k              relay.sensor k                 MOTOR, NETWORK_ACTIVITY

which is exactly the order of the in-process master (cosim.master), so both give the same result. When the world
reaches an outcome (collision, left the arena) its ack says so and the parts after it pass the outcome on without
acting, as the in-process loop stops there.

Real-time mode: FREE carries the wall-clock times [us since the Unix epoch] at which simulated time 0 and the run's
end (known to every node from its configuration) are due, in utime_start and utime_end: that sets the real-time
factor. The master repeats FREE every HEARTBEAT_S as its own heartbeat. Each node then paces itself to the wall clock
(world: a frame when its time has come; relay: each message at its release time; brain: a step when its interval
is over), takes whatever arrives late as soon as it can, and sends a STEP_ACK heartbeat (step FREE, utime = its
simulated time, and what it has to report since the last one) every HEARTBEAT_S; its last FREE ack says
{"done": true, ...}.

STEP_ACK.status_text: with status 0, empty or a JSON object (JOIN: what the node hosts; a step: the world's own
record of it, {"samples": [trajectory rows], "applied": [[motor seq, utime]]}, and {"outcome": ...} when the run
ended in it; STOP: the node's final figures); with status != 0, why the node failed.
"""

from __future__ import annotations

import json
import select
import time
from dataclasses import dataclass, field
from typing import Callable

import gapfinder
from cosim import channels
from cosim.lcm_bus import Bus

JOIN, START, STOP, FREE = -3, -1, -2, -4
STEP_NAMES = {JOIN: "JOIN", START: "START", STOP: "STOP", FREE: "FREE"}

# Parts of the three nodes, in the order they act within one step.
PARTS = ("relay.motor", "world", "relay.sensor", "brain")
START_PARTS = ("brain", "world")
NODES = ("world", "relay", "brain")

ACK_TIMEOUT_S = 1.0      # a part that has not answered a step by then has failed
JOIN_TIMEOUT_S = 60.0    # building a role (MuJoCo model, FMU instance) may take a while on a busy machine
JOIN_REPEAT_S = 0.2      # JOIN is repeated: a node may subscribe after the first one went out
POLL_S = 0.05            # how often a wait looks at the node processes
HEARTBEAT_S = 0.1        # real-time mode: how often a node says where it is
STALL_S = 1.0            # real-time mode: a node silent this long has stopped answering


def node_of(part: str) -> str:
    return part.split(".", 1)[0]


def step_name(step: int) -> str:
    return STEP_NAMES.get(step, f"step {step}")


def needs(part: str, step: int) -> tuple[tuple[str, int], ...]:
    """The (part, step) acks `part` waits for before acting on `step` (the table of the module docstring)."""
    if step == START:
        return (("brain", START),) if part == "world" else ()
    return {"relay.motor": (("brain", step - 1),), "world": (("relay.motor", step),),
            "relay.sensor": (("world", step),), "brain": (("relay.sensor", step),)}[part]


def request(run_id: str, step: int, t0_us: int = 0, t1_us: int = 0) -> gapfinder.step_request_t:
    msg = gapfinder.step_request_t()
    msg.run_id, msg.step, msg.utime_start, msg.utime_end = run_id, step, t0_us, t1_us
    return msg


def ack(run_id: str, node: str, step: int, utime: int, report: dict | None = None, error: str | None = None
        ) -> gapfinder.step_ack_t:
    msg = gapfinder.step_ack_t()
    msg.run_id, msg.node, msg.step, msg.utime = run_id, node, step, utime
    msg.status = 1 if error else 0
    msg.status_text = error if error else (json.dumps(report, sort_keys=True) if report else "")
    return msg


def report_of(msg: gapfinder.step_ack_t) -> dict:
    """The JSON object of an ok ack ({} when empty)."""
    if msg.status != 0 or not msg.status_text:
        return {}
    try:
        value = json.loads(msg.status_text)
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


class NodeFailure(RuntimeError):
    """A node failed, died or stopped answering; the message names it."""

    def __init__(self, node: str, message: str) -> None:
        super().__init__(message)
        self.node = node


# ---------------------------------------------------------------------------------------------------------------
# The master's side


Watch = Callable[[], dict[str, str]]  # node -> what happened, for every node process that has ended


@dataclass
class Coordinator:
    """Publishes requests of one run and collects the acks, with bounded waits.

    `watch` (optional) reports a node process that has ended, so a dead node is named at once rather than after
    the ack timeout.
    """

    bus: Bus
    run_id: str
    watch: Watch | None = None
    acks: dict[tuple[str, int], gapfinder.step_ack_t] = field(default_factory=dict)
    on_ack: Callable[[gapfinder.step_ack_t], None] | None = None  # every ok ack of the run, as it arrives
    failure: NodeFailure | None = None
    heard: dict[str, float] = field(default_factory=dict)  # node -> monotonic time of its last ack

    def __post_init__(self) -> None:
        self.bus.subscribe(channels.STEP_ACK, gapfinder.step_ack_t, self._on_ack)

    def _on_ack(self, _channel: str, msg: gapfinder.step_ack_t) -> None:
        if msg.run_id != self.run_id:
            return
        if msg.status != 0:  # raised by the wait (an exception must not cross the LCM callback)
            node = node_of(msg.node)
            self.failure = self.failure or NodeFailure(node, f"node {node} failed at {step_name(msg.step)}: "
                                                             f"{msg.status_text}")
            return
        self.acks[(msg.node, msg.step)] = msg
        self.heard[node_of(msg.node)] = time.monotonic()
        if self.on_ack:
            self.on_ack(msg)

    def publish(self, step: int, t0_us: int = 0, t1_us: int = 0) -> None:
        self.bus.publish(channels.STEP_REQUEST, request(self.run_id, step, t0_us, t1_us))

    def _check_processes(self, parts: tuple[str, ...], step: int, expired: bool = False) -> None:
        if self.failure:
            raise self.failure
        gone = self.watch() if self.watch else {}
        if not gone:
            return
        self.bus.drain()  # a node that answered and then left (STOP) is no failure
        for node, what in gone.items():
            if any(node_of(p) == node and (p, step) not in self.acks for p in parts):
                if step == STOP and not expired:
                    continue  # it leaves right after its STOP ack, which may still be on its way: the timeout bounds it
                raise NodeFailure(node, f"node {node} {what}")

    def wait(self, step: int, parts: tuple[str, ...], timeout_s: float, repeat_s: float | None = None,
             t0_us: int = 0, t1_us: int = 0) -> dict[str, gapfinder.step_ack_t]:
        """Request `step` and return the ack of every part; NodeFailure naming the first silent one otherwise."""
        began = time.monotonic()
        sent = began
        self.publish(step, t0_us, t1_us)
        while True:
            missing = [p for p in parts if (p, step) not in self.acks]
            if not missing:
                return {p: self.acks.pop((p, step)) for p in parts}
            now = time.monotonic()
            if now - began > timeout_s:
                self._check_processes(parts, step, expired=True)
                node = node_of(missing[0])
                raise NodeFailure(node, f"node {node} did not answer {step_name(step)} "
                                        f"({', '.join(missing)} missing) within {timeout_s:g} s")
            if repeat_s is not None and now - sent >= repeat_s:
                self.publish(step, t0_us, t1_us)
                sent = now
            self._check_processes(parts, step)
            self.bus.handle(min(POLL_S, timeout_s - (now - began)))

    def free_run(self, w0_us: int, w1_us: int, until: Callable[[], bool],
                 progress: Callable[[], None] | None = None) -> None:
        """Real-time mode: send FREE and wait until `until()` holds, failing on a node silent for STALL_S."""
        self.publish(FREE, w0_us, w1_us)
        began = sent = time.monotonic()
        while not until():
            now = time.monotonic()
            if now - sent >= HEARTBEAT_S:
                self.publish(FREE, w0_us, w1_us)
                sent = now
            for node in NODES:
                silent = now - self.heard.get(node, began)
                if silent > STALL_S:
                    self._check_processes(tuple(p for p in PARTS if node_of(p) == node), FREE)
                    raise NodeFailure(node, f"node {node} stopped answering: no heartbeat for {silent:.1f} s")
            self._check_processes(PARTS, FREE)
            self.bus.handle(POLL_S)
            if progress:
                progress()


# ---------------------------------------------------------------------------------------------------------------
# A node's side

# real-time mode: do what is due at simulated time t [us]; the next simulated time to be woken at, or (at the end)
# the node's figures of the run
Tick = Callable[[int], "int | dict"]

Act = Callable[[int, int, int], dict | None]  # (step, t0, t1) -> report of the ack (None: empty)


@dataclass
class Part:
    """One part of a node: acts on every communication step, and on START if `on_start`."""

    name: str
    act: Act
    on_start: bool = False
    done: int = JOIN  # last step acted on


class Participant:
    """Serves one run on a bus: answers JOIN, acts on each requested step when its dependencies are in, answers
    STOP with the node's report, and leaves the run. `idle_timeout_s` ends a node whose master went silent."""

    def __init__(self, bus: Bus, run_id: str, node: str, parts: list[Part], info: dict,
                 final_report: Callable[[], dict], idle_timeout_s: float = 10.0, tick: Tick | None = None,
                 t_end_us: int | None = None, beat_report: Callable[[], dict | None] | None = None) -> None:
        self.bus, self.run_id, self.node = bus, run_id, node
        self.parts = parts
        self.tick, self.t_end_us, self.beat_report = tick, t_end_us, beat_report
        self._free: gapfinder.step_request_t | None = None
        self.info = info
        self.final_report = final_report
        self.idle_timeout_s = idle_timeout_s
        self._requests: dict[int, gapfinder.step_request_t] = {}
        self._acks: dict[tuple[str, int], gapfinder.step_ack_t] = {}
        self._stopped = False
        self._acting = JOIN  # the step being worked on
        self._last_heard = time.monotonic()
        bus.subscribe(channels.STEP_REQUEST, gapfinder.step_request_t, self._on_request)
        bus.subscribe(channels.STEP_ACK, gapfinder.step_ack_t, self._on_ack)

    def _on_request(self, _channel: str, msg: gapfinder.step_request_t) -> None:
        if msg.run_id != self.run_id:
            return
        self._last_heard = time.monotonic()
        if msg.step == JOIN:
            self._publish(self.node, JOIN, 0, self.info)
        elif msg.step == STOP:
            self._publish(self.node, STOP, 0, self.final_report())
            self._stopped = True
        elif msg.step == FREE:
            self._free = self._free or msg
        else:
            self._requests[msg.step] = msg

    def _on_ack(self, _channel: str, msg: gapfinder.step_ack_t) -> None:
        if msg.run_id == self.run_id and msg.step >= START:
            self._acks[(msg.node, msg.step)] = msg

    def _publish(self, name: str, step: int, utime: int, report: dict | None) -> None:
        msg = ack(self.run_id, name, step, utime, report)
        self.bus.publish(channels.STEP_ACK, msg)
        self._acks[(name, step)] = msg

    def fail(self, error: str) -> None:
        """Tell the master this node cannot go on at the step it was working on (the master names node and reason)."""
        self.bus.publish(channels.STEP_ACK, ack(self.run_id, self.node, self._acting, 0, error=error))

    def _ready(self, part: Part) -> tuple[int, gapfinder.step_request_t, list[gapfinder.step_ack_t]] | None:
        step = START if (part.done == JOIN and part.on_start) else max(part.done + 1, 0)
        req = self._requests.get(step)
        if req is None:
            return None
        upstream = [self._acks.get(key) for key in needs(part.name, step)]
        if any(a is None for a in upstream):
            return None
        return step, req, upstream  # type: ignore[return-value]

    def _advance(self) -> bool:
        acted = False
        for part in self.parts:
            ready = self._ready(part)
            while ready:
                step, req, upstream = ready
                ended = next((r["outcome"] for r in map(report_of, upstream) if "outcome" in r), None)
                self._acting = step
                report = {"outcome": ended} if ended else part.act(step, req.utime_start, req.utime_end)
                part.done = step
                self._publish(part.name, step, req.utime_end, report)
                acted = True
                ready = self._ready(part)
        if acted:  # what no part needs any more: requests before the oldest step due, acks before that one's inputs
            low = min(part.done for part in self.parts)
            for key in [k for k in self._requests if k < low]:
                del self._requests[key]
            for key in [k for k in self._acks if k[1] < low - 1]:
                del self._acks[key]
        return acted

    def serve(self) -> None:
        """Until STOP (returns) or silence for idle_timeout_s (RuntimeError)."""
        while not self._stopped:
            if self._free is not None:
                self._run_free(self._free)
                continue
            if not self._advance():
                self.bus.handle(POLL_S)
            self._check_master()

    def _check_master(self) -> None:
        if time.monotonic() - self._last_heard > self.idle_timeout_s:
            raise RuntimeError(f"node {self.node}: no request of run {self.run_id} for "
                               f"{self.idle_timeout_s:g} s; the master is gone")

    def _wait_until(self, wall_s: float) -> None:
        """Wait for the wall clock to reach wall_s (sub-millisecond, unlike handle_timeout) or for one message,
        which is dispatched (it may change what is due)."""
        left = wall_s - time.time()
        if select.select([self.bus.lcm.fileno()], [], [], max(0.0, left))[0]:
            self.bus.lcm.handle()

    def _run_free(self, msg: gapfinder.step_request_t) -> None:
        """Real-time mode: tick at the simulated times the node asks for, mapped onto the wall clock."""
        if self.tick is None or self.t_end_us is None:
            raise RuntimeError(f"node {self.node} has no real-time mode")
        w0, span_s, t_end = msg.utime_start * 1e-6, (msg.utime_end - msg.utime_start) * 1e-6, self.t_end_us
        reached, done, beat = 0, False, 0.0
        while not self._stopped:
            now = time.time()
            wake = now + HEARTBEAT_S
            if not done and now >= w0:
                reached = min(int((now - w0) / span_s * t_end), t_end)
                self._acting = FREE
                result = self.tick(reached)
                if isinstance(result, dict):
                    done = True
                    self._publish(self.node, FREE, reached, {"done": True, **result})
                else:
                    wake = min(wake, w0 + result / t_end * span_s)
            elif not done:
                wake = min(wake, w0)
            if now - beat >= HEARTBEAT_S:
                self._publish(self.node, FREE, reached, self.beat_report() if self.beat_report else None)
                beat = now
            self._wait_until(wake)
            self._check_master()
