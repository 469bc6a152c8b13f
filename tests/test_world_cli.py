"""The world's command-line entries: MJCF export, figures, and their error messages."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import pytest

from cosim.cli import build_parser, main
from cosim.commands.run import config_from_args
from world.world import World

COSIM = [sys.executable, "-m", "cosim.cli"]


def test_world_mjcf_writes_a_document_mujoco_loads(tmp_path):
    out = tmp_path / "gaps.xml"
    assert main(["world-mjcf", "--world", "gaps", "--gap-width", "2.5", "--robot", "physical",
                 "--out", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) for i in range(model.ngeom)}
    assert {"floor", "chassis", "wall0"} <= names
    assert [p.name for p in tmp_path.iterdir()] == ["gaps.xml"]    # no temporary file left behind


@pytest.mark.parametrize("options", [
    [],  # the default: clutter at 10 % density
    ["--obstacles", "40", "--seed", "3"],
    ["--world", "gaps", "--gap-arena", "small", "--gap-width", "2.5"],
    ["--world", "corridor", "--corridor-width", "4.5", "--robot", "physical"],
    ["--world", "box", "--box-size", "big", "--plant", "nrp"],
])
def test_world_mjcf_writes_the_world_a_run_with_the_same_options_drives_in(tmp_path, options):
    out = tmp_path / "w.xml"
    assert main(["world-mjcf", *options, "--out", str(out)]) == 0
    run = config_from_args(build_parser().parse_args(["run", *options]))
    assert out.read_text() == World(run.world).mjcf
    reseeded = World(config_from_args(build_parser().parse_args(["run", *options, "--seed", "11"])).world).mjcf
    assert (reseeded != out.read_text()) == ("--world" not in options)  # only the clutter layout is drawn


@pytest.mark.parametrize("args,message", [
    (["--world", "forest"], "invalid choice: 'forest'"),
    (["--gap-width", "9", "--world", "gaps"], "gap_width_m must be in [0.5, 6.5] (got 9.0)"),
    (["--density", "0.9"], "density must be a fraction"),
    (["--robot", "tank"], "invalid choice: 'tank'"),
])
def test_world_mjcf_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    result = subprocess.run([*COSIM, "world-mjcf", *args, "--out", str(tmp_path / "x.xml")],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert not (tmp_path / "x.xml").exists()


def test_world_figures_writes_every_png(tmp_path):
    assert main(["world-figures", "--out", str(tmp_path)]) == 0
    pngs = sorted(p.name for p in tmp_path.iterdir())
    assert len(pngs) == 11 and "camera_frame.png" in pngs and "env_narrowing.png" in pngs
    for p in tmp_path.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
