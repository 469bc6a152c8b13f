"""The house: generated bindings for every LCM type, the command line's error contract, the README's commands."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile

from cosim import paths

TYPES = sorted(p.stem for p in (paths.REPO / "lcm_types").glob("*.lcm"))


def test_every_lcm_type_has_c_python_and_java_bindings(build_dir):
    assert len(TYPES) >= 7
    jar = zipfile.ZipFile(paths.TYPES_JAR)
    classes = set(jar.namelist())
    for name in TYPES:
        assert (build_dir / "lcm" / "c" / f"gapfinder_{name}.h").is_file(), name
        module = __import__(f"gapfinder.{name}", fromlist=[name])
        assert getattr(module, name)._get_packed_fingerprint()
        assert f"gapfinder/{name}.class" in classes, name


def test_readme_quick_start_holds_exactly_two_commands_and_ci_runs_the_second():
    text = (paths.REPO / "README.md").read_text()
    section = text.split("## Quick start", 1)[1]
    block = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    commands = [line for line in block.splitlines() if line.strip() and not line.startswith("#")]
    assert len(commands) == 2
    assert commands[1] in (paths.REPO / ".ci" / "run").read_text()


def test_cli_rejects_unknown_input_with_one_line_and_no_traceback():
    cosim = [sys.executable, "-m", "cosim.cli"]
    for argv, needle in ((["bench", "no-such-benchmark"], "unknown benchmark 'no-such-benchmark'"),
                         (["no-such-command"], "invalid choice")):
        result = subprocess.run(cosim + argv, capture_output=True, text=True)
        assert result.returncode == 2
        assert needle in result.stderr
        assert "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
