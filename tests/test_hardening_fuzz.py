"""Short fuzz runs of every libFuzzer target (about a minute in all), the regression inputs of earlier findings,
and the seed corpus made from a recorded distributed run (tests/fuzz/fuzzing.py, docs/hardening.md)."""

from __future__ import annotations

import subprocess

import pytest

from cosim import channels
from fuzz import fuzzing

SECONDS_PER_TARGET = 10


@pytest.fixture(scope="module")
def seeded():
    fuzzing.build()
    return fuzzing.seed()


def test_regression_inputs_of_earlier_findings_pass(seeded):
    replayed = 0
    for target in fuzzing.TARGETS:
        proc = fuzzing.replay(target)
        assert proc.returncode == 0, f"{target}: {proc.stdout[-2000:]}{proc.stderr[-4000:]}"
        replayed += len(fuzzing.regressions(target))
    assert replayed >= 5  # two LCM decoder findings, the FMI 3.0 Configuration Mode read, two FMU state times


def test_model_cache_of_the_targets_keeps_use_after_free_and_leaks_visible(seeded):
    program = str(fuzzing.binary(fuzzing.CACHE_CHECK))
    normal = subprocess.run([program, "exit"], capture_output=True, text=True, env=fuzzing.environment(""))
    assert normal.returncode == 0, normal.stdout + normal.stderr[-3000:]  # no leak report for the cached models
    assert normal.stdout.count("PASS") == 3 and "FAIL" not in normal.stdout, normal.stdout
    misuse = subprocess.run([program], capture_output=True, text=True, env=fuzzing.environment(""))
    assert misuse.returncode != 0 and "using the freed model now" in misuse.stdout
    assert "AddressSanitizer: use-after-poison" in misuse.stderr and "in gf_neuron_count" in misuse.stderr


def test_state_image_guard_of_the_targets_keeps_overflows_and_use_after_free_visible(seeded):
    program = str(fuzzing.binary(fuzzing.GUARD_CHECK))
    ok = subprocess.run([program, "ok"], capture_output=True, text=True, env=fuzzing.environment(""))
    assert ok.returncode == 0 and ok.stdout.startswith("PASS"), ok.stdout + ok.stderr[-3000:]
    for mode, report, access, where in (("short", "heap-buffer-overflow", "WRITE", "__wrap_gf_state_save"),
                                        ("freed", "heap-use-after-free", "READ", "__wrap_gf_state_load")):
        proc = subprocess.run([program, mode], capture_output=True, text=True, env=fuzzing.environment(""))
        assert proc.returncode != 0 and "buffer" in proc.stdout, (mode, proc.stdout)
        assert f"AddressSanitizer: {report}" in proc.stderr and f"{access} of size 1" in proc.stderr, proc.stderr[-3000:]
        assert f"in {where}" in proc.stderr, proc.stderr[-3000:]


def test_lcm_seeds_hold_every_channel_of_a_recorded_run(seeded):
    seeds = {}
    for path in fuzzing.seed_dir("fuzz_lcm_decode").glob("seed_*"):
        seeds.setdefault(path.name[len("seed_"):].rsplit("_", 1)[0], []).append(path.read_bytes())
    assert set(seeds) == {c.lower() for c in channels.MESSAGE_TYPES}, sorted(seeds)  # all nine channels
    for channel, lcm_type in channels.MESSAGE_TYPES.items():
        for data in seeds[channel.lower()]:
            assert data[0] == fuzzing.LCM_TYPE_INDEX[lcm_type.__name__]
            assert lcm_type.decode(data[1:]) is not None  # a real packet of the type, as recorded


def test_fmu_state_seeds_are_real_serialized_states(seeded):
    corpus = fuzzing.seed_dir("fuzz_fmu_state")
    for name, selector in (("state_fmi3", 0), ("state_fmi2", 1)):
        data = (corpus / name).read_bytes()
        assert data[0] == selector and len(data) > 100_000  # the whole network's state
        assert b"GFFMUST" in data[:64] and b"GFSN" in data  # wrapper and core magic
    # patch programs over those images: small inputs (selector bit 1), for both versions
    patches = sorted(corpus.glob("patch_*"))
    assert {p.read_bytes()[0] for p in patches} == {2, 3}, patches
    assert len(patches) == 14 and max(p.stat().st_size for p in patches) < 64


@pytest.mark.parametrize("target", fuzzing.TARGETS)
def test_short_fuzz_run_finds_nothing(seeded, target):
    result = fuzzing.run(target, seconds=SECONDS_PER_TARGET, log_name="short", keep_corpus=False)
    text = result.log.read_text(errors="replace")
    assert result.ok, f"{target}: exit {result.returncode}, findings {result.findings}\n{text[-4000:]}"
    assert "INITED" in text  # the corpus was read and run before mutating
    assert result.executions >= seeded[target], (result.executions, seeded[target])
    print(f"{target}: {result.executions} executions in {result.seconds:.0f} s")
