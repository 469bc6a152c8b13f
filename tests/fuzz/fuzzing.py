"""Build, seed and run the libFuzzer targets of tests/fuzz (used by tests/test_hardening_fuzz.py and by hand).

    .venv/bin/python tests/fuzz/fuzzing.py short [--seconds 10]       # every target for a few seconds
    .venv/bin/python tests/fuzz/fuzzing.py long [--runs 10000000] [--max-seconds S] [--targets A,B] [--keep-going]
    .venv/bin/python tests/fuzz/fuzzing.py replay                     # the regression inputs only

The targets are built in the sanitizer tree build-asan (clang, -DGF_SANITIZE=ON -DGF_FUZZ=ON). Seeds are written
afresh into build-asan/fuzz/seeds/<target>/ by every run; a long run also starts from, and grows, the corpus of
earlier long runs in build-asan/fuzz/<target>/ (a short run starts from the seeds only). The seeds are made from
the real code:
- fuzz_lcm_decode: every distinct packet of a short distributed `cosim run` (all nine channels, read back from
  the run's LCM log), prefixed with the index of its type;
- fuzz_fmu_state: the serialized states of an FMI 3.0 and an FMI 2.0 instance after four steps with events, and
  small patch programs over them (written by the target itself, GF_FUZZ_SEED_DIR);
- fuzz_fmu3_input, fuzz_fmu2_input, fuzz_snn_config: small operation programs (a normal life cycle with
  events, a state round trip, Configuration Mode, a valid and an invalid configuration).
A crash, leak or sanitizer report leaves crash-*/leak-*/oom-*/timeout-* in build-asan/fuzz/artifacts/<target>/;
tests/fuzz/regressions/<target prefix>_*.bin are earlier findings, replayed by every short run.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TREE = REPO / "build-asan"
FUZZ_DIR = REPO / "tests" / "fuzz"
REGRESSIONS = FUZZ_DIR / "regressions"
TARGETS = ("fuzz_lcm_decode", "fuzz_fmu_state", "fuzz_snn_config", "fuzz_fmu3_input", "fuzz_fmu2_input")
CACHE_CHECK = "gf_model_cache_check"  # the targets' model cache keeps what ASan sees (gf_model_cache_check.c)
GUARD_CHECK = "gf_state_guard_check"  # so does their state image guard (gf_state_guard_check.c)
# Regression files are named after the target they belong to.
REGRESSION_PREFIX = {"lcm": "fuzz_lcm_decode", "fmu3": "fuzz_fmu3_input", "fmu2": "fuzz_fmu2_input",
                     "state": "fuzz_fmu_state", "config": "fuzz_snn_config"}
# Order of the message types in fuzz_lcm_decode.c (byte 0 of an input).
LCM_TYPE_INDEX = {"event_packet_t": 0, "motor_command_t": 1, "robot_state_t": 2, "network_activity_t": 3,
                  "step_request_t": 4, "step_ack_t": 5, "run_metadata_t": 6}


def environment(target: str) -> dict[str, str]:
    """Sanitizer options: stop at the first report; malloc returning NULL on an impossible size as the C library
    does (the decoders ask for sizes read from the packet); the known lcm-gen leak on rejected input is
    suppressed for the decoder target only."""
    env = dict(os.environ)
    env["ASAN_OPTIONS"] = "allocator_may_return_null=1:detect_leaks=1:abort_on_error=0"
    env["UBSAN_OPTIONS"] = "print_stacktrace=1:halt_on_error=1"
    if target == "fuzz_lcm_decode":
        env["LSAN_OPTIONS"] = f"suppressions={FUZZ_DIR / 'lsan_lcm.supp'}"
    return env


def build(tree: Path = TREE) -> None:
    """Configure (first time) and build the sanitizer tree with the fuzz targets."""
    if not (tree / "CMakeCache.txt").exists():
        subprocess.run(["cmake", "-S", str(REPO), "-B", str(tree), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=RelWithDebInfo",
                        "-DCMAKE_C_COMPILER=clang", "-DGF_SANITIZE=ON", "-DGF_FUZZ=ON",
                        f"-DGF_PYTHON={REPO / '.venv/bin/python'}"], check=True, stdout=subprocess.DEVNULL)
    else:
        subprocess.run(["cmake", "-DGF_FUZZ=ON", str(tree)], check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", str(tree), "--parallel", "2", "--target", *TARGETS, CACHE_CHECK, GUARD_CHECK], check=True,
                   stdout=subprocess.DEVNULL)


def binary(target: str, tree: Path = TREE) -> Path:
    return tree / "tests" / "fuzz" / target


# ---- seeds ----------------------------------------------------------------------------------------------------

class Program:
    """Little-endian byte program for the FMU targets (the readers of gf_fuzz_input.h)."""

    def __init__(self) -> None:
        self.data = bytearray()

    def u8(self, *values: int) -> "Program":
        self.data += bytes(values)
        return self

    def u16(self, value: int) -> "Program":
        self.data += struct.pack("<H", value)
        return self


# op codes of fuzz_fmu3_input.c / fuzz_fmu2_input.c
FMU3 = dict(set=0, get=1, events=2, enter_config=3, exit_config=4, enter_init=5, exit_init=6, step=7,
            terminate=8, reset=9, state=10, deserialize=11, logging=12, capacity=13)
FMU2 = dict(set=0, get=1, events=2, setup=3, enter_init=4, exit_init=5, step=6, terminate=7, reset=8, state=9,
            deserialize=10, status=11)


def fmu3_programs() -> dict[str, bytes]:
    def life(p: Program, steps: int) -> Program:
        p.u8(1)  # logging on
        p.u8(FMU3["enter_init"], 0, 0, 1).u16(2000).u8(0)  # start 0 s, stop (not defined)
        p.u8(FMU3["exit_init"])
        for k in range(steps):
            p.u8(FMU3["events"], 0).u16(40 + k).u8(1, 1, 1, 1, 1)  # count 40+k, patterned x, y, polarity, t_us
            p.u8(FMU3["step"], 1, 0, 1)  # at the FMU time, one frame, arguments given
        return p

    config = Program().u8(0, FMU3["enter_config"], FMU3["capacity"], 0).u16(2000).u8(FMU3["exit_config"])
    return {
        "life": bytes(life(Program(), 4).data),
        "state": bytes(life(Program(), 2).u8(FMU3["state"], 1, 0, 0, 0, 0, 0).data),
        "config": bytes(config.data),
        "get_outputs": bytes(life(Program(), 1).u8(FMU3["get"], 3, 0).u16(10).u8(0).u16(11).u8(0).u16(14)
                             .u8(0, 0).data),
        "terminate_reset": bytes(life(Program(), 1).u8(FMU3["terminate"], FMU3["reset"], FMU3["exit_init"]).data),
    }


def fmu2_programs() -> dict[str, bytes]:
    def life(p: Program, steps: int) -> Program:
        p.u8(1)
        p.u8(FMU2["setup"], 0, 0, 0, 1).u16(2)  # start 0 s, stop not defined
        p.u8(FMU2["enter_init"], FMU2["exit_init"])
        for k in range(steps):
            p.u8(FMU2["events"], 0).u16(40 + k).u16(40 + k).u8(0, 0, 0, 0)
            p.u8(FMU2["step"], 1, 0)
        return p

    return {
        "life": bytes(life(Program(), 4).data),
        "state": bytes(life(Program(), 2).u8(FMU2["state"], 1, 0, 0, 0, 0, 0).data),
        "status": bytes(life(Program(), 1).u8(FMU2["status"], 2, 1).data),
        "terminate_reset": bytes(life(Program(), 1).u8(FMU2["terminate"], FMU2["reset"]).data),
    }


def config_programs() -> dict[str, bytes]:
    return {
        "defaults_build": bytes([0, 0, 0xFF, 0xFF, 4, 10, 10, 1, 100, 0]),
        "spinnaker_authors": bytes([1, 1, 1, 3, 0, 0, 0, 0xFF, 0xFF]),
        "set_in_range": bytes([0, 0, 1, 5, 0, 2, 1, 7, 0, 2, 1, 9, 0, 2]),
        "bad_values": bytes([0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0xF8, 0x7F, 3, 4, 1, 0xFF, 0xFF]),
        "unknown_name": bytes([0, 0, 2, 0, 5, ord("t"), ord("a"), ord("u"), ord("_"), ord("f"), 1, 0x10, 0]),
    }


def recorded_packets(limit_per_channel: int = 24) -> dict[str, bytes]:
    """Distinct packets of every channel of a short distributed run (C brain node, loopback namespace)."""
    import lcm

    from cosim import channels, netns

    out: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory() as tmp, netns.loopback_namespace():
        run = Path(tmp) / "run"
        subprocess.run([str(REPO / ".venv/bin/cosim"), "run", "--mode", "distributed", "--fmi", "c", "--duration",
                        "0.3", "--quiet", "--out", str(run)], check=True, capture_output=True, timeout=180)
        seen: dict[str, set[bytes]] = {}
        for event in lcm.EventLog(str(run / "run.lcmlog"), "r"):
            lcm_type = channels.MESSAGE_TYPES.get(event.channel)
            if lcm_type is None:
                continue
            kept = seen.setdefault(event.channel, set())
            if len(kept) < limit_per_channel and event.data not in kept:
                kept.add(event.data)
                index = LCM_TYPE_INDEX[lcm_type.__name__]
                out[f"{event.channel.lower()}_{len(kept):02d}"] = bytes([index]) + event.data
    return out


def seed(tree: Path = TREE) -> dict[str, int]:
    """Writes the seed corpora afresh (seed_dir); returns the files per target."""
    programs = {"fuzz_fmu3_input": fmu3_programs(), "fuzz_fmu2_input": fmu2_programs(),
                "fuzz_snn_config": config_programs(), "fuzz_lcm_decode": recorded_packets()}
    counts = {}
    for target in TARGETS:
        seeds = seed_dir(target, tree)
        shutil.rmtree(seeds, ignore_errors=True)
        seeds.mkdir(parents=True)
        if target == "fuzz_fmu_state":
            env = environment(target) | {"GF_FUZZ_SEED_DIR": str(seeds)}
            with tempfile.TemporaryDirectory() as empty:
                subprocess.run([str(binary(target, tree)), "-runs=0", f"-artifact_prefix={empty}/",
                                "-report_slow_units=1000000", empty], env=env, check=True, capture_output=True)
        else:
            for name, data in programs[target].items():
                (seeds / f"seed_{name}").write_bytes(data)
        counts[target] = len(list(seeds.iterdir()))
    return counts


def seed_dir(target: str, tree: Path = TREE) -> Path:
    return tree / "fuzz" / "seeds" / target


def corpus_dir(target: str, tree: Path = TREE) -> Path:
    """The corpus a long run grows (and starts from again the next time)."""
    return tree / "fuzz" / target


def regressions(target: str) -> list[Path]:
    return sorted(p for p in REGRESSIONS.glob("*.bin") if REGRESSION_PREFIX[p.name.split("_")[0]] == target)


# ---- running --------------------------------------------------------------------------------------------------

@dataclass
class Result:
    target: str
    executions: int
    seconds: float
    returncode: int
    findings: list[Path]
    log: Path

    @property
    def ok(self) -> bool:
        return self.returncode == 0 and not self.findings


def run(target: str, seconds: float | None = None, runs: int | None = None, tree: Path = TREE,
        log_name: str = "fuzz", keep_corpus: bool = True, keep_going: bool = False) -> Result:
    """Fuzzes one target from its seeds (and, keep_corpus, the corpus of earlier long runs, which then grows)
    for `seconds` or until `runs` executions; libFuzzer stops at the first finding and writes it into the
    artifacts folder. Without keep_corpus (the short runs) what it finds new is thrown away. keep_going fuzzes in
    libFuzzer's fork mode, which writes every crash, timeout and out-of-memory and goes on (a target with a known,
    not yet fixed finding still gets its hours)."""
    scratch = tempfile.TemporaryDirectory()
    corpus = corpus_dir(target, tree) if keep_corpus else Path(scratch.name)
    corpus.mkdir(parents=True, exist_ok=True)
    artifacts = tree / "fuzz" / "artifacts" / target
    artifacts.mkdir(parents=True, exist_ok=True)
    before = set(artifacts.iterdir())
    log = tree / "fuzz" / f"{target}.{log_name}.log"
    # an FMU state is ~0.7 MB and a state input walks it several times: a few ms, far more on a busy machine
    timeout = 20 if target == "fuzz_lcm_decode" else 120
    argv = [str(binary(target, tree)), str(corpus), str(seed_dir(target, tree)), f"-artifact_prefix={artifacts}/",
            "-rss_limit_mb=2560",
            "-malloc_limit_mb=16384", f"-timeout={timeout}", "-report_slow_units=1000000", "-print_final_stats=1"]
    if seconds is not None:
        argv.append(f"-max_total_time={int(seconds)}")
    if runs is not None:
        argv.append(f"-runs={runs}")
    if keep_going:
        argv += ["-fork=1", "-ignore_crashes=1", "-ignore_timeouts=1", "-ignore_ooms=1"]
    began = time.monotonic()
    with open(log, "w") as out:
        proc = subprocess.run(argv, env=environment(target), stdout=out, stderr=subprocess.STDOUT)
    secs = time.monotonic() - began
    scratch.cleanup()
    text = log.read_text(errors="replace")
    done = re.findall(r"Done (\d+) runs in", text)
    stats = re.findall(r"stat::number_of_executed_units: (\d+)", text)
    forked = re.findall(r"^#(\d+): cov: ", text, re.MULTILINE)  # fork mode: the status line of all jobs
    executions = int(done[-1]) if done else int(stats[-1]) if stats else int(forked[-1]) if forked else 0
    findings = sorted(p for p in set(artifacts.iterdir()) - before if not p.name.startswith("slow-unit-"))
    return Result(target, executions, secs, proc.returncode, findings, log)


REPLAY_TIMEOUT_S = 20  # a regression input of a hang fails after this long (each runs in well under a second)


def replay(target: str, tree: Path = TREE) -> subprocess.CompletedProcess:
    """Runs the target once over each of its regression inputs, each in a process of its own (libFuzzer stops at
    the first failing file); the exit status is the first non-zero one."""
    argv = [str(binary(target, tree)), f"-timeout={REPLAY_TIMEOUT_S}"]
    status, out, err = 0, "", ""
    for path in regressions(target):
        proc = subprocess.run([*argv, str(path)], env=environment(target), capture_output=True, text=True)
        status = status or proc.returncode
        out += proc.stdout
        err += proc.stderr
    return subprocess.CompletedProcess(argv, status, out, err)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("short", "long", "replay"))
    parser.add_argument("--seconds", type=float, default=10, help="short: seconds per target (default 10)")
    parser.add_argument("--runs", type=int, default=10_000_000, help="long: executions per target")
    parser.add_argument("--max-seconds", type=float, default=None, help="long: stop a target after this long")
    parser.add_argument("--targets", default=",".join(TARGETS), help="comma-separated subset of the targets")
    parser.add_argument("--keep-going", action="store_true",
                        help="long: record every finding and go on (libFuzzer fork mode) instead of stopping at the first")
    args = parser.parse_args(argv)
    targets = [t for t in args.targets.split(",") if t]
    unknown = set(targets) - set(TARGETS)
    if unknown:
        parser.error(f"--targets: unknown {', '.join(sorted(unknown))} (known: {', '.join(TARGETS)})")
    build()
    failed = False
    for target in targets:
        r = replay(target)
        print(f"{target}: {len(regressions(target))} regression inputs, exit {r.returncode}", flush=True)
        for line in r.stderr.splitlines() if r.returncode else []:
            if line.startswith(("SUMMARY:", "Running: ")) or "runtime error" in line or "ERROR: libFuzzer" in line:
                print("   ", line, flush=True)
        failed |= r.returncode != 0
    if args.mode == "replay":
        return int(failed)
    print("seeds:", seed(), flush=True)
    for target in targets:
        if args.mode == "short":
            result = run(target, seconds=args.seconds, log_name="short", keep_corpus=False)
        else:
            result = run(target, seconds=args.max_seconds, runs=args.runs, log_name="long", keep_going=args.keep_going)
        print(f"{target}: {result.executions} executions in {result.seconds:.0f} s, exit {result.returncode}, "
              f"findings {[str(p) for p in result.findings]}, log {result.log}", flush=True)
        failed |= not result.ok
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
