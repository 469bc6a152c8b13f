"""Environments: the clutter placement rule, both density measures against the calibration table, geometry."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from world import RobotConfig, World, WorldConfig
from world.density import paper_pixel_density, true_coverage
from world.environments import NARROWING_SECTIONS, WALL_THICKNESS_M, build_layout
from world.mjcf import build_mjcf

# environments-spec.md appendix A: N -> (true coverage %, paper pixel density %)
CALIBRATION = {100: (3.88, 8.80), 300: (11.16, 23.91), 499: (17.88, 36.17)}
# the exact union area scatters by at most 0.13 points (s.d. per layout, appendix A); the JPEG count also depends
# on the encoder build (a few per cent)
TRUE_TOLERANCE_PCT, PIXEL_TOLERANCE_PCT = 0.3, 1.0


def _layout(**kwargs):
    cfg = WorldConfig(**kwargs)
    return build_layout(cfg, np.random.default_rng(cfg.seed))


def test_clutter_follows_the_authors_placement_rule():
    lay = _layout(obstacle_count=499, seed=4)
    c = lay.centre
    assert lay.obstacle_count == 499 and not lay.is_wall.any()
    assert c.min() >= -25.0 and c.max() <= 24.975 + 1e-9
    grid = (c + 25.0) / 0.025
    assert np.allclose(grid, np.rint(grid), atol=1e-6)
    assert not np.any((np.abs(c[:, 0]) <= 2.0) & (np.abs(c[:, 1]) <= 2.0))
    assert np.allclose(lay.half, 0.5) and np.allclose(lay.top, 2.0)
    # some centre must land just outside the clear square: the zone is a square on centres, not a disc
    assert np.min(np.max(np.abs(c), axis=1)) < 3.0


def test_count_is_drawn_from_1_to_499_when_not_given():
    counts = {_layout(seed=s).obstacle_count for s in range(12)}
    assert all(1 <= n <= 499 for n in counts) and len(counts) == 12


def test_circle_clear_zone_keeps_footprints_2m_away():
    lay = _layout(obstacle_count=400, clear_zone="circle2m", seed=1)
    gap = np.maximum(np.abs(lay.centre) - 0.5, 0.0)
    assert np.hypot(gap[:, 0], gap[:, 1]).min() >= 2.0


@pytest.mark.parametrize("count", sorted(CALIBRATION))
def test_both_density_measures_match_the_calibration_table(count):
    true_pct, pixel_pct = CALIBRATION[count]
    layouts = [_layout(obstacle_count=count, seed=s) for s in range(2)]
    true = np.mean([true_coverage(lay) for lay in layouts]) * 100
    pixel = np.mean([paper_pixel_density(lay) for lay in layouts]) * 100
    assert abs(true - true_pct) < TRUE_TOLERANCE_PCT
    assert abs(pixel - pixel_pct) < PIXEL_TOLERANCE_PCT


def test_true_coverage_is_exact_for_overlapping_boxes():
    lay = _layout(obstacle_count=2, seed=0)
    lay.centre[:] = [[5.0, 5.0], [5.5, 5.25]]          # overlap 0.5 x 0.75
    assert true_coverage(lay) == pytest.approx((2 - 0.375) / 2500, abs=1e-12)
    lay.centre[:] = [[24.9, 0.0], [-10.0, -10.0]]      # 0.6 of the first one lies inside the arena
    assert true_coverage(lay) == pytest.approx(1.6 / 2500, abs=1e-12)


def test_target_density_reaches_the_paper_measure():
    w = World(WorldConfig(density=0.20, seed=5))
    assert abs(w.density_paper - 0.20) < 0.015
    assert 0.08 < w.density_true < 0.11


def test_start_zone_is_free_in_every_environment():
    for env in ("clutter", "gaps", "corridor", "narrowing", "box", "robot_corridor"):
        w = World(WorldConfig(environment=env, density=0.38 if env == "clutter" else None, seed=9))
        s = w.state()
        assert not s.collision and w.outcome is None, env
        assert s.clearance_surface_m > 0.8, env


def _clear_span(lay, x, y0, y1, step=0.01):
    """Free length along a vertical line x inside [y0, y1]."""
    ys = np.arange(y0, y1, step) + step / 2
    inside = np.zeros_like(ys, dtype=bool)
    for (cx, cy), (hx, hy) in zip(lay.centre, lay.half):
        if abs(x - cx) < hx:
            inside |= np.abs(ys - cy) < hy
    return (~inside).sum() * step


@pytest.mark.parametrize("arena,back,front", [("large", -11.0, 5.0), ("small", -9.0, 3.0)])
def test_gap_arenas(arena, back, front):
    lay = _layout(environment="gaps", gap_arena=arena, gap_width_m=2.5)
    assert lay.arena_bounds == (back, front, -8.0, 8.0)
    # divider at x = -3: the clear openings are the fixed 4 m gap and the variable one
    assert _clear_span(lay, -3.0, -7.9, 7.9) == pytest.approx(4.0 + 2.5, abs=0.02)
    assert _clear_span(lay, -3.0, 1.0, 5.0) == pytest.approx(4.0, abs=0.02)
    assert _clear_span(lay, -3.0, -3.5, -1.0) == pytest.approx(2.5, abs=0.02)


@pytest.mark.parametrize("width", [6.0, 5.0, 4.5])
def test_corridor_widths(width):
    lay = _layout(environment="corridor", corridor_width_m=width)
    for x in (-40.0, -20.0, 0.0):
        assert _clear_span(lay, x, -width / 2, width / 2) == pytest.approx(width - WALL_THICKNESS_M, abs=0.02)
    assert lay.start == (1.0, 0.0, np.pi)


def test_narrowing_corridor_sections():
    lay = _layout(environment="narrowing")
    for x0, x1, width in NARROWING_SECTIONS:
        x = (x0 + x1) / 2
        assert _clear_span(lay, x, -width / 2, width / 2) == pytest.approx(width - WALL_THICKNESS_M, abs=0.02), x0


def test_every_environment_compiles_in_mujoco_with_both_robots():
    for env in ("clutter", "gaps", "corridor", "narrowing", "box", "robot_corridor"):
        lay = _layout(environment=env, obstacle_count=30 if env == "clutter" else None)
        for robot in ("kinematic", "physical"):
            cfg = WorldConfig(environment=env)
            model = mujoco.MjModel.from_xml_string(build_mjcf(lay, cfg.camera, RobotConfig(model=robot)))
            assert model.ngeom >= lay.count + 2
            assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "event_camera") >= 0


def test_same_seed_same_arena():
    a, b, c = (_layout(density=0.3, seed=s) for s in (11, 11, 12))
    assert a.centre.tobytes() == b.centre.tobytes()
    assert a.centre.shape != c.centre.shape or a.centre.tobytes() != c.centre.tobytes()


@pytest.mark.parametrize("kwargs,message", [
    ({"environment": "forest"}, "environment must be one of"),
    ({"seed": -1}, "seed must be an integer in 0..2^63-1 (got -1)"),
    ({"obstacle_count": 10, "density": 0.1}, "density must be None when obstacle_count is given"),
    ({"density": 0.6}, "density must be a fraction in [0, 0.45] (paper measure) (got 0.6)"),
    ({"corridor_width_m": float("nan")}, "corridor_width_m must be in [0.6, 20]"),
    ({"obstacle_texture": "dots"}, "obstacle_texture must be one of grating, checkerboard"),
    ({"start": (0.0, 1.0)}, "start must be three finite numbers"),
    ({"camera": {"cap": 5}}, "camera must be a CameraConfig"),
    ({"robot": RobotConfig(physics_dt_us=3000)}, "camera.period_us must be a multiple of robot.physics_dt_us=3000"),
])
def test_bad_configuration_names_the_field_and_the_value(kwargs, message):
    from cosim.errors import UserError

    with pytest.raises(UserError) as err:
        WorldConfig(**kwargs)
    assert message in str(err.value)
