"""`cosim bench snn` prints every figure the SNN issue asks for, with the network's fixed sizes; its speeds are
figures to read, not to assert (the machine is shared), so only their consistency is checked here."""

from __future__ import annotations

import subprocess
import sys

REQUIRED = ("snn.empty.rtf", "snn.grating5hz.rtf", "snn.cap.rtf", "snn.neurons", "snn.synapses", "snn.state_bytes")


def test_bench_snn_prints_the_required_figures():
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "bench", "snn"], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    figures = dict(line.split(": ", 1) for line in result.stdout.splitlines())
    assert all(key in figures for key in REQUIRED), sorted(figures)
    value = {key: float(v) for key, v in figures.items()}
    assert value["snn.neurons"] == 4227
    assert value["snn.synapses"] == 291_440
    assert 0 < value["snn.state_bytes"] < 1 << 20
    assert value["snn.grating5hz.events_per_s"] == 51_140
    assert value["snn.cap.events_per_s"] == 200_000
    for scenario in ("empty", "grating5hz", "cap"):
        assert value[f"snn.{scenario}.rtf"] >= value[f"snn.{scenario}.rtf_median"] > 0
    # more input, more work: the order holds in any machine state, the ratios are far from 1
    assert value["snn.empty.rtf_median"] > value["snn.grating5hz.rtf_median"] > value["snn.cap.rtf_median"]
    assert value["snn.grating5hz.speedup_over_stepwise"] > 1
