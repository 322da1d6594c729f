"""The Blender rig and the C++ forward kinematics describe the same machine."""
import math

import numpy as np
import pytest

from semtwin.blender import rig as rig_module

# Blender stores and composes transforms in single precision: a coordinate of magnitude m carries
# a rounding of about m * 6e-8 per operation, i.e. some 1e-5 mm over this ~100 mm chamber after
# a few compositions. The C++ side is double precision and is the twin's reference.
FLOAT32_TOLERANCE_MM = 2e-5
FLOAT32_TOLERANCE_DEG = 5e-5


def random_configuration(rng, setup):
    values = {}
    for j in setup.joints:
        if j.movable:
            values[j.name] = rng.uniform(j.lower, j.upper)
    return values


def rotation_angle_deg(a, b):
    """Angle of the rotation between two poses; atan2 keeps it accurate near zero, where acos is not."""
    r = a[:3, :3].T @ b[:3, :3]
    s = np.linalg.norm([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    c = (np.trace(r) - 1.0) / 2.0
    return math.degrees(math.atan2(s, c))


def test_blender_rig_matches_cpp_forward_kinematics(rig):
    import bpy

    setup, kin = rig_module.setup_of(rig)
    rng = np.random.default_rng(2)
    worst_mm, worst_deg = 0.0, 0.0
    for _ in range(25):
        accepted = rig_module.set_joints(rig, random_configuration(rng, setup))
        bpy.context.view_layer.update()
        truth = kin.forward(accepted)
        names = [("frame:" + f, f) for f in ("marker", "left.tip", "right.tip")]
        names += [("body:" + b.name, b.name) for b in setup.bodies]
        for obj_name, key in names:
            blender_pose = rig_module.world_matrix(bpy.data.objects[obj_name])
            worst_mm = max(worst_mm, np.linalg.norm(blender_pose[:3, 3] - truth[key][:3, 3]))
            worst_deg = max(worst_deg, rotation_angle_deg(blender_pose, truth[key]))
    print(f"worst rig/C++ disagreement: {worst_mm:.2e} mm, {worst_deg:.2e} deg")
    assert worst_mm < FLOAT32_TOLERANCE_MM
    assert worst_deg < FLOAT32_TOLERANCE_DEG


def test_camera_object_sits_where_cpp_puts_it(rig):
    import bpy

    from semtwin.conventions import opencv_from_blender_local

    setup, kin = rig_module.setup_of(rig)
    cam = bpy.data.objects["camera:" + setup.camera.name]
    blender_pose = opencv_from_blender_local(rig_module.world_matrix(cam))
    truth = kin.chamber_from_camera({})
    assert np.linalg.norm(blender_pose[:3, 3] - truth[:3, 3]) < FLOAT32_TOLERANCE_MM
    assert rotation_angle_deg(blender_pose, truth) < FLOAT32_TOLERANCE_DEG


def test_moving_a_joint_moves_what_it_carries(rig):
    import bpy

    before = {n: rig_module.world_matrix(bpy.data.objects[n]) for n in ("frame:marker", "frame:left.tip", "body:column")}
    rig_module.set_joints(rig, {"stage.z": 20.0})
    bpy.context.view_layer.update()
    after = {n: rig_module.world_matrix(bpy.data.objects[n]) for n in before}
    # stage.z is the working distance: 5 mm more lowers the marker and the probes (on the stage) by 5 mm
    for n in ("frame:marker", "frame:left.tip"):
        assert after[n][2, 3] - before[n][2, 3] == pytest.approx(-5.0, abs=1e-4)
    np.testing.assert_allclose(after["body:column"], before["body:column"])


def test_out_of_range_joint_is_refused_and_nothing_moves(rig):
    import bpy

    rig_module.set_joints(rig, {"stage.x": 3.0})
    before = rig_module.joint_values(rig)
    with pytest.raises(ValueError, match=r"joint 'stage.tilt': 50 deg is outside its limits \[-5, 45\] deg"):
        rig_module.set_joints(rig, {"stage.x": 4.0, "stage.tilt": 50.0})
    with pytest.raises(ValueError, match="not a finite number"):
        rig_module.set_joints(rig, {"left.c": float("nan")})
    with pytest.raises(ValueError, match="unknown joint 'stage.w'"):
        rig_module.set_joints(rig, {"stage.w": 1.0})
    assert rig_module.joint_values(rig) == before


def test_values_snap_to_the_actuator_steps(rig):
    accepted = rig_module.set_joints(rig, {"stage.x": 12.5031, "stage.rz": 10.1, "stage.tilt": 3.3})
    assert accepted["stage.x"] == pytest.approx(12.504, abs=1e-12)
    assert accepted["stage.rz"] == pytest.approx(10.08, abs=1e-12)
    assert accepted["stage.tilt"] == pytest.approx(3.5, abs=1e-12)
    assert rig_module.joint_values(rig)["stage.x"] == pytest.approx(12.504, abs=1e-12)


def test_edits_that_bypass_the_api_are_snapped_or_put_back(rig):
    rig_module.set_joints(rig, {"stage.y": 5.0})
    rig["stage.y"] = 7.0011  # what a UI slider does
    assert rig_module.enforce_limits(rig) is None
    assert rig["stage.y"] == pytest.approx(7.002, abs=1e-12)
    rig["stage.y"] = 99.0  # Python can bypass the UI's hard limits
    message = rig_module.enforce_limits(rig)
    assert "stage.y" in message and "outside its limits" in message
    assert rig["stage.y"] == pytest.approx(7.002, abs=1e-12)


def test_a_malformed_setup_leaves_the_existing_rig_alone(rig, tmp_path):
    import bpy

    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "broken", "bodies": []}')
    rig_module.set_joints(rig, {"stage.x": 2.0})
    with pytest.raises(ValueError, match="bad.json"):
        rig_module.build_rig(str(bad))
    assert rig_module.find_rig(bpy.context.scene) is not None
    assert rig_module.joint_values(rig)["stage.x"] == pytest.approx(2.0)
