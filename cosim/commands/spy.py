"""`cosim spy`: watch the LCM traffic.

- `cosim spy`: lcm-spy (needs an X display) with the generated gapfinder_types.jar on its class path, so every
  channel of the contract is decoded with its type name;
- `cosim spy --text`: a terminal view for headless machines: per channel the message rate, bandwidth, decoded
  type name, undecodable packets and the latest message decoded;
- `cosim spy --screenshot PNG`: lcm-spy on a private Xvfb display for --duration seconds, then a screenshot of
  its window (for documentation and the headless test).
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim import lcm_bus, lcm_codec, paths
from cosim.config import positive_seconds
from cosim.errors import UserError
from cosim.rundir import check_output

SPY_WINDOW_TITLE = "LCM Spy"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("spy", help="watch LCM traffic (lcm-spy, or --text in a terminal)", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    lcm_bus.add_url_argument(p)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--text", action="store_true", help="terminal view instead of the lcm-spy window")
    mode.add_argument("--screenshot", metavar="PNG", type=Path,
                      help="run lcm-spy on a private Xvfb display and save a screenshot of its window")
    p.add_argument("--interval", type=float, default=None, help="--text: seconds between refreshes (default 1)")
    p.add_argument("--duration", type=float, default=None,
                   help="seconds to run (--text: default until Ctrl-C; --screenshot: default 5)")
    p.add_argument("--channels", default=None, help="--text: channel regular expression (default .*)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # options of the terminal view (and --duration of a window that runs until closed) would be ignored
    for option, value, goes_with in (("--interval", args.interval, args.text), ("--channels", args.channels, args.text),
                                     ("--duration", args.duration, args.text or args.screenshot)):
        if value is not None and not goes_with:
            raise UserError(f"{option} must go with --text{'' if option != '--duration' else ' or --screenshot'} "
                            f"(got {option} {value} for the lcm-spy window)")
    interval = positive_seconds("--interval", 1.0 if args.interval is None else args.interval)
    if args.duration is not None:
        positive_seconds("--duration", args.duration)
    channels = lcm_bus.check_channels(".*" if args.channels is None else args.channels)
    url = lcm_bus.check_shared(lcm_bus.resolve_url(args.lcm_url))
    if args.text:
        return text_view(url, channels, interval, args.duration)
    if args.screenshot:
        screenshot(url, args.screenshot, args.duration or 5.0)
        return 0
    if not os.environ.get("DISPLAY"):
        raise UserError("no X display (DISPLAY is not set): use --text, or --screenshot PNG for a headless capture")
    argv, env = spy_command(url)
    os.execve(argv[0], argv, env)  # lcm-spy replaces this process, so Ctrl-C and kill reach it directly
    return 0


def spy_command(url: str) -> tuple[list[str], dict[str, str]]:
    """argv and environment of lcm-spy with the contract's jar on its class path."""
    jar = paths.built("lcm/gapfinder_types.jar")
    env = dict(os.environ)
    env["CLASSPATH"] = os.pathsep.join(p for p in (str(jar), env.get("CLASSPATH", "")) if p)
    return [str(paths.lcm_tool("lcm-spy")), f"--lcm-url={url}"], env


# ---------------------------------------------------------------------------------------------------------------
# Headless screenshot.

def _require(tool: str) -> str:
    found = shutil.which(tool)
    if not found:
        raise UserError(f"{tool} is not installed: run ./setup.sh")
    return found


def _wait_for_window(display_env: dict[str, str], title: str, timeout_s: float) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = subprocess.run([_require("xdotool"), "search", "--name", f"^{title}$"], env=display_env,
                               capture_output=True, text=True)
        if found.returncode == 0 and found.stdout.split():
            return found.stdout.split()[0]
        time.sleep(0.2)
    raise UserError(f"lcm-spy opened no window titled {title!r} within {timeout_s:.0f} s")


def screenshot(url: str, png: Path, duration_s: float) -> None:
    """lcm-spy on a private Xvfb display; after duration_s, its window is saved to `png` (written atomically)."""
    png = png.resolve()
    check_output(png, "--screenshot")
    xvfb = subprocess.Popen([_require("Xvfb"), "-displayfd", "1", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    spy = None
    try:
        display = xvfb.stdout.readline().strip()
        if not display.isdigit():
            raise UserError("Xvfb did not start (no display number)")
        argv, env = spy_command(url)
        env["DISPLAY"] = f":{display}"
        log_file = tempfile.TemporaryFile("w+")
        spy = subprocess.Popen(argv, env=env, stdout=log_file, stderr=subprocess.STDOUT, text=True)
        window = _wait_for_window(env, SPY_WINDOW_TITLE, timeout_s=30)
        time.sleep(duration_s)
        tmp = png.with_name(f".{png.name}.tmp.png")
        subprocess.run([_require("import"), "-window", window, str(tmp)], env=env, check=True, capture_output=True)
        os.replace(tmp, png)
        log_file.seek(0)
        types = re.findall(r"Found \d+ LCM types", log_file.read())
        print(f"lcm-spy: {types[0] if types else 'no LCM types found'}")
        print(f"window: {SPY_WINDOW_TITLE!r} (id {window}) on display :{display}")
        print(f"screenshot: {png}")
    finally:
        for proc in (spy, xvfb):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


# ---------------------------------------------------------------------------------------------------------------
# Terminal view.

@dataclass
class ChannelView:
    """Traffic of one channel: recent (time, bytes) pairs for rates, the latest packet, undecodable count."""

    recent: collections.deque = field(default_factory=collections.deque)
    total: int = 0
    undecodable: int = 0
    latest: bytes = b""  # the latest decodable packet, else the latest packet

    def add(self, now: float, data: bytes) -> None:
        self.recent.append((now, len(data)))
        self.total += 1
        lcm_type = lcm_codec.type_of(data)
        try:
            if lcm_type is None:
                raise lcm_codec.FingerprintMismatch("unknown type")
            lcm_codec.check_layout(lcm_type, data)
        except lcm_codec.DecodeError:
            self.undecodable += 1
            if self.undecodable < self.total:
                return
        self.latest = data

    def rates(self, now: float, window_s: float) -> tuple[float, float]:
        while self.recent and self.recent[0][0] < now - window_s:
            self.recent.popleft()
        return len(self.recent) / window_s, sum(size for _, size in self.recent) / window_s


def describe(data: bytes, width: int) -> tuple[str, str]:
    """(type name, one-line decoded summary) of a packet; fields in declaration order, long arrays elided."""
    lcm_type = lcm_codec.type_of(data)
    if lcm_type is None:
        return "?", f"unknown fingerprint 0x{bytes(data[:8]).hex()}"
    try:
        msg = lcm_codec.decode(lcm_type, data)
    except lcm_codec.DecodeError as err:
        return lcm_type.__name__, f"undecodable: {err}"
    parts = []
    for name in msg.__slots__:
        parts.append(f"{name}={_short(getattr(msg, name))}")
    line = " ".join(parts)
    return lcm_type.__name__, line if len(line) <= width else line[: width - 3] + "..."


def _short(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        head = ", ".join(_short(v) for v in value[:4])
        return f"[{len(value)}: {head}{', ...' if len(value) > 4 else ''}]"
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def render(views: dict[str, ChannelView], now: float, window_s: float, width: int) -> str:
    lines = [f"{'channel':<20} {'type':<20} {'Hz':>8} {'KB/s':>9} {'msgs':>8} {'undecodable':>11}"]
    for channel in sorted(views):
        view = views[channel]
        hz, bytes_per_s = view.rates(now, window_s)
        type_name, summary = describe(view.latest, width - 4)
        lines.append(f"{channel:<20} {type_name:<20} {hz:8.1f} {bytes_per_s / 1024:9.1f} {view.total:8d} "
                     f"{view.undecodable:11d}")
        lines.append(f"    {summary}")
    if not views:
        lines.append("(no traffic yet)")
    return "\n".join(lines)


def text_view(url: str, channels: str, interval_s: float, duration_s: float | None) -> int:
    lc = lcm_bus.open_lcm(url)
    views: dict[str, ChannelView] = collections.defaultdict(ChannelView)
    lc.subscribe(channels, lambda channel, data: views[channel].add(time.monotonic(), data))
    tty = sys.stdout.isatty()
    start = time.monotonic()
    next_render = start + interval_s
    end = start + duration_s if duration_s else float("inf")
    print(f"cosim spy --text on {url}, channels {channels!r}", flush=True)
    while True:
        now = time.monotonic()
        if now >= next_render or now >= end:
            # lines are cut to the terminal's width; piped output keeps them whole
            width = shutil.get_terminal_size().columns if tty else 10_000
            text = render(views, now, interval_s, width)
            sys.stdout.write(("\x1b[H\x1b[2J" if tty else "") + text + "\n" + ("" if tty else "\n"))
            sys.stdout.flush()
            next_render = now + interval_s
            if now >= end:
                return 0
        lc.handle_timeout(max(1, int(1000 * (min(next_render, end) - now))))
