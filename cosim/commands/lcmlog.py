"""`cosim log FILE`: record LCM traffic with lcm-logger until Ctrl-C, SIGTERM or --duration.

The real lcm-logger binary runs as a child in its own session; SIGINT and SIGTERM sent to `cosim log` are passed
on to it, so it flushes and closes the log ("Logger exiting") before `cosim log` returns. The log is written
under a temporary name next to FILE and moved onto FILE when the logger has stopped.

`play_log()` plays a log with lcm-logplayer the same way; `cosim replay` uses it.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import threading
from pathlib import Path

import lcm

from cosim import lcm_bus, paths
from cosim.config import positive_seconds
from cosim.errors import UserError
from cosim.rundir import check_output, check_path

LOG_MAGIC = bytes.fromhex("eda1da01")  # every event of an LCM log starts with it (lcm eventlog.c)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("log", help="record LCM traffic to a log file (lcm-logger)", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", type=Path, help="log file to write")
    lcm_bus.add_url_argument(p)
    p.add_argument("--channels", default=".*", help="channel regular expression to record (default .*)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds (default: on signal)")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.duration is not None:
        positive_seconds("--duration", args.duration)
    lcm_bus.check_channels(args.channels)
    path = record(args.file, lcm_bus.check_shared(lcm_bus.resolve_url(args.lcm_url)), args.channels, args.duration,
                  args.force)
    events, size = summarize(path)
    print(f"log: {path} ({events} messages, {size} bytes)")
    return 0


def logger_command(path: Path, url: str, channels: str = ".*") -> list[str]:
    # --quiet: no per-second status lines; --force: the temporary file is ours to overwrite.
    return [str(paths.lcm_tool("lcm-logger")), f"--lcm-url={url}", f"--channel={channels}", "--quiet", "--force",
            str(path)]


def player_command(path: Path, url: str, speed: float = 1.0, channels: str | None = None) -> list[str]:
    argv = [str(paths.lcm_tool("lcm-logplayer")), f"--lcm-url={url}", f"--speed={speed}"]
    if channels:
        argv.append(f"--regexp={channels}")
    return argv + [str(path)]


def run_child(argv: list[str], timeout_s: float | None = None) -> int:
    """Run argv in its own session, passing SIGINT/SIGTERM on to it; after timeout_s it gets a SIGINT."""
    child = subprocess.Popen(argv, start_new_session=True)

    def forward(signum: int, _frame: object) -> None:
        child.send_signal(signum)

    # Handlers can only be installed from the main thread; elsewhere the caller owns signal handling.
    in_main = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)} if in_main else {}
    try:
        try:
            return child.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            child.send_signal(signal.SIGINT)
            return child.wait()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def record(path: Path, url: str, channels: str = ".*", duration_s: float | None = None, force: bool = False) -> Path:
    """Log the traffic of `url` to `path` until a signal or duration_s; returns the path written."""
    path = path.resolve()
    if not path.parent.is_dir():
        raise UserError(f"log folder {path.parent} does not exist")
    check_output(path, "log file")
    if path.exists() and not force:
        raise UserError(f"log file {path} exists: pass --force to overwrite it")
    partial = path.with_name(f".{path.name}.part")
    try:  # here, not in lcm-logger, so that a folder it cannot write is named
        partial.touch()
    except OSError as err:
        raise UserError(f"log file {path} cannot be written ({err.strerror})") from None
    status = run_child(logger_command(partial, url, channels), duration_s)
    if partial.exists():
        if status == 0 or partial.stat().st_size > 0:  # whatever was recorded is kept, even if the logger failed
            os.replace(partial, path)
        else:
            partial.unlink()
    if status != 0:
        raise UserError(f"lcm-logger exited with status {status} (LCM URL {url!r})")
    if not path.exists():
        raise UserError(f"lcm-logger wrote no log file {path}")
    return path


def check_log_file(path: Path) -> None:
    """An existing file that starts as an LCM log (lcm's reader takes any other file for an empty log)."""
    check_path(path, "log")
    if not path.exists():
        raise UserError(f"log file {path} does not exist")
    if not path.is_file():
        raise UserError(f"log must be an LCM log file (got {str(path)!r}, which is not a file)")
    try:
        with path.open("rb") as handle:
            head = handle.read(len(LOG_MAGIC))
    except OSError as err:
        raise UserError(f"{path}: cannot read the log ({err.strerror})") from None
    if head != LOG_MAGIC:
        what = "an empty file" if not head else f"a file that starts with {head.hex()}, not {LOG_MAGIC.hex()}"
        raise UserError(f"log must be an LCM log file (got {str(path)!r}, {what})")


def summarize(path: Path) -> tuple[int, int]:
    """(messages, bytes) of a log file."""
    log = lcm.EventLog(str(path), "r")
    try:
        return sum(1 for _ in log), path.stat().st_size
    finally:
        log.close()


def play_log(path: Path, url: str | None = None, speed: float = 1.0, channels: str | None = None) -> int:
    """Publish the messages of the log `path` with their original spacing divided by `speed`; blocks until the
    end of the log or a signal; returns lcm-logplayer's exit status."""
    path = Path(path)
    if not speed > 0:
        raise UserError(f"replay speed must be > 0 (got {speed})")
    check_log_file(path)
    url = lcm_bus.check_shared(lcm_bus.resolve_url(url))
    status = run_child(player_command(path, url, speed, channels))
    if status > 0:  # it says why on stderr; a signal (negative status) is the user's stop
        raise UserError(f"lcm-logplayer exited with status {status} playing {path} (LCM URL {url!r})")
    return status
