"""Soak: one distributed real-time run (world, relay and C brain node as processes, paced to the wall clock) with
the memory of every process sampled while it runs; at the end the run's latency, late commands and lost packets.

    .venv/bin/python tests/hardening/soak.py --minutes 30 [--out DIR] [--period 10] [-- more cosim run options]

Runs in its own loopback network namespace (python -m cosim.netns). Writes DIR/memory.csv (seconds, total RSS
and RSS per process in kB) next to the run folder DIR/run, and prints `key: value` lines:
rss_<process>_kb per process and in total (mean over the second sixth of the run -> mean over the last sixth,
growth in %, least-squares slope over the second half in kB/min), latency p50/p99/max per channel,
commands_late, packets_lost, lcm_seq_gaps, lcm_faults (what the master's bus saw lost, duplicated, reordered or
foreign, per channel) and udp_rcvbuf_errors (datagrams the kernel dropped for a full socket buffer in the run's
namespace). Exit 1 if a process grows by more than 5 % (or 1 MiB, whichever is more) or any packet is lost.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
GROWTH_LIMIT_PCT = 5.0
# a process that lags behind the bus keeps a larger LCM receive ring buffer afterwards (LCM replaces a full one by
# one 1.5 times as large, starting at 1000 KiB): one step of up to 1500 KiB once the new buffer is touched, not
# growth (a stall of 250 ms on a loaded machine: the C brain node 5496 -> 6952 kB in one 5 s sample, flat after)
GROWTH_LIMIT_KB = 1600


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            children = [int(c) for c in Path(f"/proc/{p}/task/{p}/children").read_text().split()]
        except FileNotFoundError:
            continue
        out += children
        todo += children
    return out


def _rss_kb(pid: int) -> tuple[str, int] | None:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except (FileNotFoundError, ProcessLookupError):
        return None
    if "cosim.netns" in cmdline:  # the namespace wrapper, not a part of the run
        return None
    rss = next((int(line.split()[1]) for line in status.splitlines() if line.startswith("VmRSS:")), 0)
    for name in ("gf_brain_node", "cosim.nodes.world", "cosim.nodes.relay", "cosim.nodes.brain", "cosim run"):
        if name in cmdline:
            return name.replace("cosim.nodes.", "").replace("cosim run", "master"), rss
    return None


def udp_rcvbuf_errors(pid: int) -> int | None:
    """RcvbufErrors of the UDP counters in the network namespace of process `pid` (None if it has gone)."""
    try:
        lines = [line.split() for line in Path(f"/proc/{pid}/net/snmp").read_text().splitlines()
                 if line.startswith("Udp:")]
    except (FileNotFoundError, ProcessLookupError):
        return None
    return int(dict(zip(lines[0][1:], lines[1][1:]))["RcvbufErrors"])


def sample(root: int) -> dict[str, int]:
    rss: dict[str, int] = {}
    for pid in _descendants(root):
        found = _rss_kb(pid)
        if found:
            rss[found[0]] = rss.get(found[0], 0) + found[1]
    return rss


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--out", type=Path, default=None, help="folder for run/ and memory.csv (must not exist)")
    parser.add_argument("--period", type=float, default=10.0, help="seconds between memory samples")
    parser.add_argument("extra", nargs="*", help="more `cosim run` options (after --)")
    args = parser.parse_args(argv)
    if not 0 < args.minutes <= 24 * 60 or not 0 < args.period <= 600:
        parser.error(f"--minutes must be within 0..1440 and --period within 0..600 (got {args.minutes}, {args.period})")
    out = args.out or REPO / "runs" / time.strftime("soak-%Y%m%d-%H%M%S")
    out.mkdir(parents=True)
    cmd = [sys.executable, "-m", "cosim.netns", str(REPO / ".venv/bin/cosim"), "run", "--mode", "realtime", "--fmi",
           "c", "--duration", str(args.minutes * 60), "--quiet", "--out", str(out / "run"), *args.extra]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    began = time.monotonic()
    rows: list[tuple[float, dict[str, int]]] = []
    rcvbuf_errors = None
    while proc.poll() is None:
        rss = sample(proc.pid)
        if rss:
            rows.append((time.monotonic() - began, rss))
        inside = _descendants(proc.pid)  # the namespace wrapper's children run in the run's namespace
        errors = udp_rcvbuf_errors(inside[0]) if inside else None
        rcvbuf_errors = rcvbuf_errors if errors is None else errors
        time.sleep(args.period)
    stdout, stderr = proc.communicate()
    names = sorted({n for _, r in rows for n in r})
    with open(out / "memory.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seconds", "total_kb", *[f"{n}_kb" for n in names]])
        for t, r in rows:
            w.writerow([f"{t:.1f}", sum(r.values()), *[r.get(n, 0) for n in names]])
    if proc.returncode != 0:
        print(f"run failed (exit {proc.returncode}): {stderr.strip().splitlines()[-1:]}")
        return 1
    summary = json.loads((out / "run" / "summary.json").read_text())
    # while every process of the set is up, after start-up: the second sixth of the samples against the last sixth
    full = [(t, r) for t, r in rows if len(r) == len(names)]
    t = np.array([x for x, _ in full])
    sixth = max(1, len(full) // 6)
    figures: dict[str, object] = {"wall_minutes": round((time.monotonic() - began) / 60, 2),
                                  "memory_samples": len(full)}
    mean_kb = {}  # process -> (start, end)
    for name in ["total", *names]:
        kb = np.array([sum(r.values()) if name == "total" else r[name] for _, r in full], dtype=float)
        start, end = kb[sixth:2 * sixth].mean(), kb[-sixth:].mean()
        half = len(kb) // 2
        slope = np.polyfit(t[half:] / 60.0, kb[half:], 1)[0] if len(kb) - half >= 2 else 0.0
        mean_kb[name] = start, end
        figures[f"rss_{name}_kb"] = f"{start:.0f} -> {end:.0f} ({100.0 * (end - start) / start:+.1f} %, " \
                                    f"{slope:+.0f} kB/min)"
    rt = summary["realtime"]
    figures.update({f"latency_{ch}_ms": f"p50 {v['p50']:.2f} p99 {v['p99']:.2f} max {v['max']:.2f} of {v['messages']}"
                    for ch, v in rt["latency_ms"].items()})
    faults = {channel: {k: v for k, v in f.items() if k in ("lost", "duplicates", "reordered", "foreign") and v}
              for channel, f in summary["lcm_channels"].items()}
    faults = {channel: f for channel, f in faults.items() if f}
    figures.update({"commands_late": f"{rt['commands_late']['late']} of {rt['commands_late']['of']}",
                    "packets_lost": summary["packets_lost"], "lcm_seq_gaps": summary["lcm_seq_gaps"] or 0,
                    "lcm_faults": faults or 0, "udp_rcvbuf_errors": rcvbuf_errors,
                    "received": {c: f["received"] for c, f in summary["lcm_channels"].items()},
                    "outcome": summary["outcome"], "run": out / "run"})
    for key, value in figures.items():
        print(f"{key}: {value}")
    flat = all(end - start <= max(GROWTH_LIMIT_PCT / 100 * start, GROWTH_LIMIT_KB)
               for start, end in (mean_kb[n] for n in names))
    lossless = summary["packets_lost"] == 0 and not summary["lcm_seq_gaps"] and not faults
    return 0 if flat and lossless else 1


if __name__ == "__main__":
    sys.exit(main())
