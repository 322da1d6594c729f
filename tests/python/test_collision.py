"""The collision world from Python: joint dicts in, numpy points out, errors as ValueError."""
import json
import math
import os

import numpy as np
import pytest

import semtwin

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
LIFTED = {"left.b": -2.0, "right.b": -2.0}  # both tips raised off the marker's cubes


@pytest.fixture(scope="module")
def setup():
    return semtwin.load_setup(REFERENCE)


@pytest.fixture()
def world(setup):
    return semtwin.CollisionWorld(setup)


def pairs(found):
    return {frozenset((d.body_a, d.body_b)) for d in found}


def two_spheres(gap_axis=(1.0, 2.0, 2.0)):
    scene = {
        "name": "two spheres",
        "bodies": [
            {"name": "chamber"},
            {"name": "marker"},
            {"name": "a", "shapes": [{"type": "sphere", "radius": 2}]},
            {"name": "b", "shapes": [{"type": "sphere", "radius": 1.5}]},
        ],
        "joints": [
            {"name": "chamber.marker", "type": "fixed", "parent": "chamber", "child": "marker",
             "origin": {"xyz": [500, 0, 0]}},
            {"name": "a.slide", "type": "prismatic", "parent": "chamber", "child": "a", "axis": list(gap_axis),
             "limits": [-50, 50], "step": 1e-6, "home": 0},
            {"name": "b.mount", "type": "fixed", "parent": "chamber", "child": "b", "origin": {"xyz": [10, -3, 4]}},
        ],
        "camera": {"resolution": [640, 480], "focal_length_mm": 8, "pixel_pitch_mm": 0.01, "frame_rate_hz": 50},
        "marker": {"body": "marker", "plate": [10, 10, 1.96], "cubes": {"rows": 1, "cols": 1, "size": 0.5}},
    }
    return semtwin.CollisionWorld(semtwin.parse_setup(json.dumps(scene)))


def test_pairs_and_settings(world, setup):
    assert "left_probe" in world.moving_bodies and "column" not in world.moving_bodies
    excluded = {frozenset((a, b)): reason for a, b, reason in world.excluded_pairs}
    assert "joint 'stage.tilt'" in excluded[frozenset(("stage_z", "stage_tilt"))]
    assert "stage_y's top face" in excluded[frozenset(("stage_y", "frame"))]
    assert ("left_probe", "right_probe") in world.checked_pairs
    assert world.warning_distance("left_probe", "marker") == pytest.approx(0.5)
    assert world.warning_distance("column", "marker") == pytest.approx(1.0)
    assert setup.collision.warning_distance_mm == pytest.approx(0.5)
    assert {(p.a, p.b) for p in setup.collision.allowed} == {("stage_y", "frame"), ("column", "bse_detector")}


def test_two_spheres_closed_form():
    w = two_spheres()
    axis = np.array([1.0, 2.0, 2.0]) / 3
    centre_b = np.array([10.0, -3.0, 4.0])
    for v in (-5.0, 0.0, 4.0, 20.0):
        d = w.distance("a", "b", {"a.slide": v})
        centre_a = v * axis
        u = (centre_b - centre_a) / np.linalg.norm(centre_b - centre_a)
        assert d.distance_mm == pytest.approx(np.linalg.norm(centre_b - centre_a) - 3.5, abs=1e-9)
        assert isinstance(d.point_a, np.ndarray) and d.point_a.shape == (3,)
        np.testing.assert_allclose(d.point_a, centre_a + 2 * u, atol=1e-9)
        np.testing.assert_allclose(d.point_b, centre_b - 1.5 * u, atol=1e-9)


def test_reference_collisions(world):
    assert pairs(world.colliding_pairs(LIFTED)) == set()
    assert frozenset(("marker", "left_probe")) in pairs(world.colliding_pairs({"left.b": 3.0}))
    tilted = pairs(world.colliding_pairs(dict(LIFTED, **{"stage.z": 3.0, "stage.tilt": 30.0})))
    assert frozenset(("bse_detector", "stage_tilt")) in tilted
    assert frozenset(("column", "left_arm")) in tilted
    crossed = dict(LIFTED, **{"left.c": 8.0, "right.c": 8.0})
    assert frozenset(("left_probe", "right_probe")) in pairs(world.colliding_pairs(crossed))
    # Querying at given joints does not move the world.
    assert world.configuration == semtwin.KinematicTree(semtwin.load_setup(REFERENCE)).home()


def test_bad_joints_keep_the_last_valid_state(world):
    good = world.set_configuration(dict(LIFTED, **{"stage.x": 4.0}))
    for bad in ({"left.a": math.nan}, {"left.a": 500.0}, {"stage.w": 1.0}):
        with pytest.raises(ValueError):
            world.set_configuration(bad)
        assert world.configuration == good
    with pytest.raises(ValueError):
        world.distance("left_probe", "nobody")
    with pytest.raises(ValueError):
        world.colliding_pairs({"left.b": float("inf")})


def test_warnings_and_clearances(world):
    world.set_configuration({"left.b": 1.0, "right.b": -3.0})  # the left tip some 0.45 mm above a cube
    near = world.distance("left_probe", "marker")
    assert 0 < near.distance_mm < 0.5
    warned = {frozenset((w.body_a, w.body_b)): w for w in world.warnings()}
    w = warned[frozenset(("left_probe", "marker"))]
    assert w.distance_mm == pytest.approx(near.distance_mm, abs=1e-9)
    assert w.warning_distance_mm == pytest.approx(0.5)
    clear = world.clearances()
    assert set(clear) == set(world.moving_bodies)
    assert clear["left_probe"].body_b == "marker"
    assert clear["left_probe"].distance_mm == pytest.approx(near.distance_mm, abs=1e-9)
    listed = world.distances(threshold_mm=5.0)
    assert all(d.distance_mm < 5.0 for d in listed)
    assert [d.distance_mm for d in listed] == sorted(d.distance_mm for d in listed)
    chosen = world.distances(pairs=[("left_probe", "right_probe")])
    assert len(chosen) == 1 and chosen[0].distance_mm > 1


def test_measure(world):
    k = semtwin.KinematicTree(semtwin.load_setup(REFERENCE))
    q = dict(LIFTED, **{"right.c": 3.0})
    world.set_configuration(q)
    tips = world.measure("left.tip", "right.tip")
    left = k.chamber_from_frame("left.tip", q)[:3, 3]
    right = k.chamber_from_frame("right.tip", q)[:3, 3]
    assert tips.distance_mm == pytest.approx(np.linalg.norm(left - right), abs=1e-12)
    above = k.chamber_from_frame("marker", q) @ np.array([0.0, 0.0, 3.0, 1.0])
    m = world.measure(above[:3], "body:marker")
    assert m.distance_mm == pytest.approx(2.0, abs=1e-6)  # over the 1 mm centre cube
    assert not m.inside
    with pytest.raises(ValueError):
        world.measure("nothing", "left.tip")
    with pytest.raises(ValueError):
        world.measure([1.0, 2.0], "left.tip")


def test_motion_limiting(world):
    start = {"left.b": -3.0, "left.c": 5.0, "right.b": -3.0}
    world.set_configuration(start)
    limit = world.limit_motion({"left.b": 20.0})
    assert not limit.reached
    assert set(limit.stopped_by) == {"marker", "left_probe"}
    assert 3.0 < limit.configuration["left.b"] < 4.0
    assert 0 < limit.fraction < 1
    assert world.colliding_pairs(limit.configuration) == []
    assert world.configuration["left.b"] == -3.0  # limit_motion does not move the world
    moved = world.move({"left.b": 20.0})
    assert world.configuration == moved.configuration
    free = world.limit_motion({"left.b": -4.0})
    assert free.reached and free.stopped_by is None
    with pytest.raises(ValueError):
        world.limit_motion({"left.b": math.nan})


def test_resting_probe_cannot_be_pushed_in(world):
    # With both tips lowered onto their cubes: pushing down is refused, lifting is allowed.
    world.set_configuration({"left.b": 2.0, "right.b": 2.0})
    down = world.limit_motion({"left.b": 4.0})
    assert down.fraction == 0 and not down.reached
    assert frozenset(("marker", "left_probe")) in {frozenset(p) for p in down.start_collisions}
    assert world.limit_motion({"left.b": -2.0, "right.b": -2.0}).reached
