"""Architecture A in headless Blender: captured frames (the IR camera model on the twin's renders,
with their own noise) mapped onto the rig by the same code `semtwin map` runs, bad frames
included."""
import csv
import os
import shutil

import bpy
import cv2
import numpy as np
import pytest

from semtwin import cli
from semtwin.blender import rig as rig_module
from semtwin.blender import map_run

from conftest import REFERENCE


CAPTURED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "cycles_mapping")


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = rig_module.build_rig(REFERENCE)
    _, kin = rig_module.setup_of(rig)
    frames = tmp_path_factory.mktemp("frames")
    # Cycles frames through the IR camera model, 16 samples, rendered once by
    # scripts/make_cycles_test_frames.py (tests/data/cycles_mapping); the bad ones made here.
    for name, captured in (("00_home", "home"), ("01_x_plus_half", "x_plus_half"),
                           ("03_no_marker", "x_plus_half_no_marker"), ("06_x_plus_half_again", "x_plus_half_again"),
                           ("07_jump", "x_plus_5")):
        shutil.copyfile(os.path.join(CAPTURED, captured + ".png"), frames / (name + ".png"))
    cv2.imwrite(str(frames / "02_black.png"), np.zeros((576, 604), np.uint8))
    (frames / "04_corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + os.urandom(2000))
    small = cv2.resize(cv2.imread(str(frames / "01_x_plus_half.png"), cv2.IMREAD_UNCHANGED), (320, 240))
    cv2.imwrite(str(frames / "05_wrong_size.png"), small)

    out = tmp_path_factory.mktemp("track") / "track.csv"
    blend = out.parent / "track.blend"
    results = map_run.run_map(REFERENCE, str(frames), str(out), save_blend=str(blend), samples=128)
    rig = rig_module.find_rig(bpy.context.scene)
    return {"results": results, "csv": out, "blend": blend, "rig": rig, "kin": kin, "frames": frames}


def test_good_frames_are_mapped_near_the_truth(mapped):
    r = mapped["results"]
    for i, x in ((0, 12.5), (1, 13.0), (6, 13.0)):
        assert r[i]["status"] != "lost", r[i]["message"]
        print(f"frame {i}: stage.x {r[i]['joints']['stage.x']:.4f} (true {x}), "
              f"y {r[i]['joints']['stage.y']:.4f}, z {r[i]['joints']['stage.z']:.4f}, "
              f"reprojection {r[i]['reprojection_px']:.3f} px")
        # Single frames of a 10 mm marker at 100 mm through a noisy analogue camera, no render
        # loop: measured 0.06-0.45 mm off here (docs/mapping.md); the reprojection stays far
        # under a pixel. The bound catches a broken chain (a wrong branch, a unit or pixel error).
        assert abs(r[i]["joints"]["stage.x"] - x) < 0.6
        assert abs(r[i]["joints"]["stage.y"] - 12.5) < 0.6
        assert abs(r[i]["joints"]["stage.z"] - 15.0) < 0.6
        assert r[i]["reprojection_px"] < 0.6
        # The last step aligned the marker's textured pixels with the frame (on Cycles frames
        # through the camera model, not only on drawings).
        assert r[i]["surface_pixels"] > 500, r[i]["photometric_message"]


@pytest.mark.parametrize("index,why", [(2, "no features"), (3, "match the marker|agree|survive"),
                                       (4, "not an image OpenCV can read"), (5, "the camera gives 604x576"),
                                       (7, "sudden jump|agree|match the marker|survive")])
def test_bad_frames_are_lost_with_their_reason(mapped, index, why):
    import re

    r = mapped["results"][index]
    assert r["status"] == "lost"
    assert re.search(why, r["message"]), r["message"]


def test_the_rig_holds_the_last_good_frame(mapped):
    r = mapped["results"]
    rig_values = rig_module.joint_values(mapped["rig"])
    # Frame 7 (a jump) was not written: the rig shows frame 6.
    for name in ("stage.x", "stage.y", "stage.z"):
        assert rig_values[name] == pytest.approx(r[6]["joints"][name], abs=1e-9)


def test_csv_and_keyframes(mapped):
    with open(mapped["csv"], newline="") as f:
        rows = list(csv.reader(f))
    joints = ["stage.z", "stage.tilt", "stage.y", "stage.x", "stage.rz"]
    # The original columns keep their names and order; the live ones follow.
    assert rows[0] == ["frame", "status", *joints, "reprojection_px", "matches", "inliers",
                       "time_s", "latency_ms", "message", *(f"sigma.{j}" for j in joints)]
    assert len(rows) == 1 + 8
    assert rows[3][1] == "lost" and rows[3][2] == ""  # a lost frame writes no joints...
    assert rows[3][12]  # ...and says why
    assert float(rows[2][5]) == pytest.approx(mapped["results"][1]["joints"]["stage.x"], abs=1e-6)
    bpy.ops.wm.open_mainfile(filepath=str(mapped["blend"]))
    rig = rig_module.find_rig(bpy.context.scene)
    curve = next(c for c in rig.animation_data.action.fcurves if c.data_path == '["stage.x"]')
    frames = sorted(int(k.co[0]) for k in curve.keyframe_points)
    assert frames == [1, 2, 7]  # one keyframe per mapped frame


def test_registration_at_the_start_corrects_every_good_frame(mapped, tmp_path):
    said = []
    results = map_run.run_map(REFERENCE, str(mapped["frames"]), str(tmp_path / "track.csv"), samples=128,
                                register=True, say=said.append)
    kin = mapped["kin"]
    home = kin.home()
    assert any("camera registered at the start configuration" in line for line in said), said
    first = results[0]
    assert first["registered"]
    for j in kin.joints_moving("marker"):  # the registering frame maps onto the start exactly
        assert first["joints"][j] == pytest.approx(home[j], abs=1e-9), j
    assert results[1]["registered"] and abs(results[1]["joints"]["stage.x"] - 13.0) < 0.6
    assert results[2]["status"] == "lost" and "registered" not in results[2]


def test_the_render_loop_refines_its_best_view_with_settled_takes(mapped, tmp_path):
    import shutil

    frames = tmp_path / "frames"
    frames.mkdir()
    shutil.copy(mapped["frames"] / "01_x_plus_half.png", frames / "01_x_plus_half.png")
    results = map_run.run_map(REFERENCE, str(frames), str(tmp_path / "track.csv"), samples=64,
                                start={"stage.x": 12.9}, max_renders=2, settled_takes=2)
    r = results[0]
    assert r["status"] != "lost", r["message"]
    assert 1 <= r["renders"] <= 2 and r["takes"] == 2
    # One pass per render and one against the mean of the best view's three takes: the last.
    assert len(r["disparity_per_pass"]) == 1 + r["renders"] + 1
    assert r["photometric_rms"] == pytest.approx(r["disparity_per_pass"][-1])
    # One frame through the noisy camera model, renders at 64 samples: the bound of the frames
    # above (the precision is the demo's to measure, docs/mapping.md).
    assert abs(r["joints"]["stage.x"] - 13.0) < 0.6, r["joints"]
    args = cli._parser().parse_args(["map", "--frames", str(frames), "--out", str(tmp_path / "t.csv"),
                                     "--reference", "cycles", "--settled-takes", "2"])
    with pytest.raises(ValueError, match="render-loop"):
        cli.cmd_map(args)
    # The render loop is Cycles': asked for on the native references, map says what to add.
    args = cli._parser().parse_args(["map", "--frames", str(frames), "--out", str(tmp_path / "t.csv"),
                                     "--render-loop", "2"])
    with pytest.raises(ValueError, match="--reference cycles"):
        cli.cmd_map(args)
