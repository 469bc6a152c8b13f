"""`cosim replay LOG`: feed the event packets of a recorded LCM log into the SNN open-loop; write its motor output.

The packets of the channel (default EVENTS_DELAYED, what the brain received in the run; EVENTS when the log has
no delayed packets) are published on an in-process memq bus to the same brain node the master uses, released in
the communication step in which their utime falls, so events reach the network at utime + dt + one camera period
exactly as in the run. The brain, the step and the camera period come from the log's RUN_METADATA (the run's
resolved configuration) unless given here. Replaying a run's own log reproduces its motor.csv (without the
applied_us column, which needs the robot).

With --to-lcm the log is instead played onto the LCM network with lcm-logplayer (for lcm-spy or external nodes).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import lcm

from cosim import channels
from cosim.errors import UserError

BRAINS = {"3": "fmi3", "2": "fmi2", "c": "c"}
DEFAULT_PERIOD_US = 5000
DEFAULT_EVENTS_PER_FRAME = 1000


@dataclass
class Recording:
    packets: list[tuple[int, bytes]]   # (utime, encoded event packet) in log order
    channel: str
    metadata: dict | None
    last_motor_us: int | None
    unread_bytes: int = 0  # the bytes after a damaged event, where LCM's reader stops


def read_log(path: Path, channel: str | None) -> Recording:
    """The event packets, the run metadata and the last motor command time of a log."""
    import gapfinder
    from cosim.commands.lcmlog import check_log_file
    from cosim.lcm_codec import DecodeError, decode, decode_event_packet

    check_log_file(path)
    try:
        log = lcm.EventLog(str(path), "r")
    except (OSError, ValueError) as err:
        raise UserError(f"{path} is not an LCM log ({err})") from None
    by_channel: dict[str, list[tuple[int, bytes]]] = {channels.EVENTS: [], channels.EVENTS_DELAYED: []}
    wanted = {channel} if channel else set(by_channel)
    metadata, last_motor = None, None
    try:
        for event in log:
            try:
                if event.channel in wanted:
                    packet = decode_event_packet(event.data)
                    by_channel.setdefault(event.channel, []).append((packet.utime, event.data))
                elif event.channel == channels.RUN_METADATA and metadata is None:
                    metadata = json.loads(decode(gapfinder.run_metadata_t, event.data).config_json)
                elif event.channel == channels.MOTOR:
                    last_motor = decode(gapfinder.motor_command_t, event.data).utime
            except (DecodeError, json.JSONDecodeError) as err:
                raise UserError(f"{path}: bad message on channel {event.channel}: {err}") from None
        unread = log.size() - log.tell()
    except OSError as err:
        raise UserError(f"{path}: cannot read the log ({err})") from None
    finally:
        log.close()
    chosen = channel or (channels.EVENTS_DELAYED if by_channel[channels.EVENTS_DELAYED] else channels.EVENTS)
    if not by_channel.get(chosen):
        raise UserError(f"{path} holds no event packets on channel {chosen}")
    return Recording(by_channel[chosen], chosen, metadata, last_motor, unread)


def _object(value: object, name: str) -> dict:
    if not isinstance(value, dict):
        raise UserError(f"the log's RUN_METADATA {name} must be a JSON object (got {str(value)[:80]!r})")
    return value


def _positive_int(section: dict, name: str, default: int) -> int:
    value = section.get(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise UserError(f"the log's RUN_METADATA config.world.camera.{name} must be a positive integer "
                        f"(got {value!r})")
    return value


def _run_settings(meta: dict | None) -> tuple[dict, int, int]:
    """The run configuration of the log's metadata (empty without), its camera period [us] and events per frame."""
    run = _object(_object(meta or {}, "message").get("config", {}), "config")
    camera = _object(_object(run.get("world", {}), "config.world").get("camera", {}), "config.world.camera")
    return (run, _positive_int(camera, "period_us", DEFAULT_PERIOD_US),
            _positive_int(camera, "cap", DEFAULT_EVENTS_PER_FRAME))


def _brain_config(run: dict, fmi: str | None) -> object:
    from cosim.config import BrainConfig

    brain = _object(run.get("brain", {}), "config.brain")
    brain = {**brain, **({"kind": BRAINS[fmi]} if fmi else {})}
    try:
        return BrainConfig(**brain)
    except TypeError as err:
        raise UserError(f"the log's RUN_METADATA brain configuration is not understood ({err})") from None


def replay(recording: Recording, fmi: str | None = None, step_ms: float | None = None,
           duration_s: float | None = None) -> list[tuple]:
    """Motor rows (MOTOR_COLUMNS of the run folder) of the brain fed with the recording's packets."""
    from cosim.brains import open_brain
    from cosim.config import ms_to_us, seconds_to_us
    from cosim.lcm_bus import Bus
    from cosim.roles import BrainNode

    run, period, cap = _run_settings(recording.metadata)
    step_name = "--step" if step_ms is not None else "the log's RUN_METADATA config.step_ms"
    step_ms = step_ms if step_ms is not None else run.get("step_ms", 5.0)
    step = ms_to_us(step_name, step_ms)
    if step <= 0 or step % 100:
        raise UserError(f"{step_name} must be a positive multiple of 0.1 ms (got {step_ms})")
    if duration_s is not None:
        end = seconds_to_us("--duration", duration_s)
    elif recording.last_motor_us is not None:
        end = recording.last_motor_us
    else:
        end = max(u for u, _ in recording.packets) + 2 * period
    rows: list[tuple] = []

    def on_output(msg: object) -> None:
        rows.append((msg.seq, msg.utime, None, msg.forward_velocity, msg.yaw_rate, msg.turning, msg.winner,
                     msg.ofi_rate_hz))

    bus = Bus("memq://")
    brain = open_brain(_brain_config(run, fmi), step, period, cap)
    try:
        node = BrainNode(bus, brain, period, on_output=on_output)
        node.start()
        packets, i = recording.packets, 0
        for k in range(-(-end // step)):
            t0, t1 = k * step, (k + 1) * step
            while i < len(packets) and packets[i][0] < t1:
                bus.lcm.publish(channels.EVENTS_DELAYED, packets[i][1])
                i += 1
            bus.drain()
            node.step(t0, t1)
    finally:
        brain.close()
        bus.close()
    return rows


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="feed a recorded event log into the SNN open-loop", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", type=Path, help="LCM log file, e.g. a run folder's run.lcmlog")
    p.add_argument("--channel", default=None, choices=(channels.EVENTS_DELAYED, channels.EVENTS),
                   help="channel of the event packets (default: EVENTS_DELAYED if the log has it, else EVENTS)")
    p.add_argument("--fmi", default=None, choices=tuple(BRAINS),
                   help="SNN host: 3 / 2 = the FMI 3.0 / 2.0 FMU, c = the C core (default: the run's)")
    p.add_argument("--step", type=float, default=None, metavar="MS",
                   help="communication step [ms], a multiple of 0.1 ms (default: the run's, else 5)")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="simulated time to replay [s] (default: up to the log's last motor command)")
    p.add_argument("--out", type=Path, default=None, metavar="CSV",
                   help="motor output file (default: LOG with the suffix .replay_motor.csv)")
    p.add_argument("--to-lcm", action="store_true",
                   help="instead, play the whole log onto LCM with lcm-logplayer")
    p.add_argument("--speed", type=float, default=None, help="--to-lcm: playback speed factor (default: 1)")
    p.add_argument("--lcm-url", default=None, metavar="URL", help="--to-lcm: LCM URL (default: $LCM_DEFAULT_URL "
                                                                  "or loopback multicast)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from cosim.commands.lcmlog import check_log_file, play_log

    # options of the other way to replay would be ignored
    others = ("--speed", "--lcm-url") if not args.to_lcm else ("--channel", "--fmi", "--step", "--duration", "--out")
    for option in others:
        value = getattr(args, option[2:].replace("-", "_"))
        if value is not None:
            raise UserError(f"{option} must {'be left out with' if args.to_lcm else 'go with'} --to-lcm (got "
                            f"{option} {value}{' with --to-lcm' if args.to_lcm else ' without it'})")
    if args.to_lcm:
        return play_log(args.log, args.lcm_url, 1.0 if args.speed is None else args.speed)
    from cosim.recorder import MOTOR_COLUMNS, csv_text
    from cosim.rundir import check_output, write_output

    check_log_file(args.log)
    out = args.out or args.log.with_name(args.log.name + ".replay_motor.csv")
    check_output(out)  # before the replay, which can take long
    if out.exists() and out.samefile(args.log):
        raise UserError(f"--out must not be the log itself (got {str(out)!r}, which the replay reads)")
    recording = read_log(args.log, args.channel)
    if recording.unread_bytes:
        print(f"cosim replay: warning: {args.log} is damaged: LCM's reader stops {recording.unread_bytes} bytes "
              f"before its end; replaying the {len(recording.packets)} packets before that", file=sys.stderr)
    rows = replay(recording, args.fmi, args.step, args.duration)
    write_output(out, csv_text(MOTOR_COLUMNS, rows))
    print(f"{len(rows)} motor commands from {len(recording.packets)} {recording.channel} packets", file=sys.stderr)
    print(out)
    return 0
