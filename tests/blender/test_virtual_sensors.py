"""Collisions in the rig: moves stop before contact, near bodies are coloured, distances read out."""
import pytest

from semtwin.blender import rig as rig_module


def test_a_probe_lowered_onto_the_marker_stops_at_contact(rig):
    accepted = rig_module.set_joints(rig, {"left.b": 20.0})
    assert not rig_module.last_motion["reached"]
    assert set(rig_module.last_motion["stopped_by"]) == {"marker", "left_probe"}
    assert 1.0 < accepted["left.b"] < 2.0  # the tip is 1 mm above a cube at home
    assert rig_module.collisions(rig) == []


def test_mapping_style_writes_are_not_limited_but_flagged(rig):
    rig_module.set_joints(rig, {"left.b": 3.0}, limit_motion=False)
    assert rig_module.joint_values(rig)["left.b"] == pytest.approx(3.0)
    assert ("marker", "left_probe") in {(a, b) for a, b, _ in rig_module.collisions(rig)}


def test_near_bodies_are_coloured_and_listed(rig):
    import bpy

    rig_module.set_joints(rig, {"left.b": 1.0})
    warnings = rig_module.update_proximity(rig)
    assert any({w.body_a, w.body_b} == {"marker", "left_probe"} for w in warnings)
    assert tuple(bpy.data.objects["body:left_probe"].color) == pytest.approx((1.0, 0.55, 0.0, 1.0))
    assert tuple(bpy.data.objects["body:column"].color) == pytest.approx((1.0, 1.0, 1.0, 1.0))
    rig_module.set_joints(rig, {"left.b": 0.0})
    assert rig_module.update_proximity(rig) == []
    assert tuple(bpy.data.objects["body:left_probe"].color) == pytest.approx((1.0, 1.0, 1.0, 1.0))


def test_distance_readout_between_tip_and_marker(rig):
    world = rig_module.collision_world_of(rig)
    far = world.measure("left.tip", "body:marker", rig_module.joint_values(rig)).distance_mm
    rig_module.set_joints(rig, {"left.b": 1.0})
    near = world.measure("left.tip", "body:marker", rig_module.joint_values(rig)).distance_mm
    assert 0 < near < far <= 1.0 + 1e-6
