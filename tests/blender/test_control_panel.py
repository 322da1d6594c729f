"""The Control panel's operators on the motorised set-up: arm (the simulated plant), a set-point
from the rig's sliders with its ghost, the loop's state and log, the emergency stop, disarm.
The plant's camera is the native renderer (no Cycles); the drives are sped up so the move takes
a few frames."""
import bpy
import pytest

from semtwin.blender import control_session
from semtwin.blender import rig as rig_module

from conftest import ROOT

MOTORISED = ROOT + "/scenes/hitachi_s4500_motorised.json"


def test_arm_go_ghost_state_log_estop_disarm(addon, tmp_path):
    assert bpy.ops.semtwin.build_rig(filepath=MOTORISED) == {"FINISHED"}
    rig = rig_module.find_rig(bpy.context.scene)
    settings = bpy.context.scene.semtwin_control
    settings.plant = "sim:2"
    settings.log_path = str(tmp_path / "control.log")
    settings.tolerance_um = 200.0  # coarse renders: the panel's wiring is tested here, docs/control.md the precision
    settings.tolerance_deg = 0.3
    settings.settle_frames = 4
    settings.fast_renders = True
    settings.speed_scale = 5.0
    assert bpy.ops.semtwin.control_arm() == {"FINISHED"}
    session = control_session.current()
    assert session.wait_ready(120), session.error
    assert hasattr(bpy.types, "SEMTWIN_PT_control")

    start_x = rig["stage.x"]
    rig["stage.x"] = start_x - 0.3  # the operator drags the slider: the set-point
    assert bpy.ops.semtwin.control_go() == {"FINISHED"}
    ghost = control_session.ghost_matrix("stage_x")
    assert ghost is not None
    kin = rig_module.setup_of(rig)[1]
    expected = kin.forward(kin.validate({**rig_module.joint_values(rig)}))["stage_x"]
    assert ghost.translation[0] == pytest.approx(expected[0][3], abs=1e-4)
    assert session.wait(120)
    session.tick()
    r = session.result
    assert r["status"] == "reached", r["reason"]
    assert abs(r["truth"]["stage.x"] - (start_x - 0.3)) < 0.25
    assert abs(r["truth"]["stage.x"] - start_x) > 0.05  # it moved
    assert rig["stage.x"] == pytest.approx(r["measured"]["stage.x"])  # the rig shows the stage as measured
    lines = [text for text, _ in session.status_lines()]
    assert lines[0].startswith("settled")
    assert any(text.startswith("stage.x: error") for text in lines)
    assert any("\tmove\tstage.x\t" in line for line in session.log_tail(50))
    assert (tmp_path / "control.log").read_text().count("\tmeasure\t") >= 1

    # The emergency stop refuses the next set-point until reset.
    assert bpy.ops.semtwin.control_emergency_stop() == {"FINISHED"}
    with pytest.raises(RuntimeError, match="emergency stop"):
        bpy.ops.semtwin.control_go()
    assert bpy.ops.semtwin.control_reset() == {"FINISHED"}
    assert not session.station.emergency
    assert bpy.ops.semtwin.control_disarm() == {"FINISHED"}
    assert control_session.current() is None


def test_arm_refuses_a_set_up_without_actuators(addon):
    bpy.ops.semtwin.build_rig(filepath=ROOT + "/scenes/hitachi_s4500.json")
    with pytest.raises(RuntimeError, match="declares no actuators"):
        bpy.ops.semtwin.control_arm()
    assert control_session.current() is None
