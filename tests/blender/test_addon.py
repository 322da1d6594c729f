"""The add-on registers in Blender, and its operators drive the rig and report errors."""
import bpy
import pytest

from semtwin.blender import rig as rig_module

from conftest import REFERENCE


def test_operators_build_move_and_home(addon):
    assert bpy.ops.semtwin.build_rig(filepath=REFERENCE) == {"FINISHED"}
    rig = rig_module.find_rig(bpy.context.scene)
    assert rig is not None
    assert bpy.ops.semtwin.set_joints(values="stage.x=20, stage.tilt=12") == {"FINISHED"}
    assert rig_module.joint_values(rig)["stage.x"] == pytest.approx(20.0)
    assert bpy.ops.semtwin.home() == {"FINISHED"}
    assert rig_module.joint_values(rig)["stage.x"] == pytest.approx(12.5)
    assert hasattr(bpy.types, "SEMTWIN_PT_joints")


def test_operator_reports_bad_values_and_nothing_moves(addon):
    bpy.ops.semtwin.build_rig(filepath=REFERENCE)
    rig = rig_module.find_rig(bpy.context.scene)
    before = rig_module.joint_values(rig)
    with pytest.raises(RuntimeError, match="outside its limits"):  # operator ERROR reports surface like this
        bpy.ops.semtwin.set_joints(values="stage.z=1")
    with pytest.raises(RuntimeError, match="not of the form"):
        bpy.ops.semtwin.set_joints(values="stage.z")
    assert rig_module.joint_values(rig) == before


def test_slider_edits_are_snapped_by_the_handler(addon):
    bpy.ops.semtwin.build_rig(filepath=REFERENCE)
    rig = rig_module.find_rig(bpy.context.scene)
    rig["stage.tilt"] = 7.3
    rig.update_tag()
    bpy.context.view_layer.update()  # runs depsgraph_update_post
    assert rig["stage.tilt"] == pytest.approx(7.5)


def test_build_reports_a_malformed_setup(addon, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": 3}')
    with pytest.raises(RuntimeError, match="name: expected a string"):
        bpy.ops.semtwin.build_rig(filepath=str(bad))
