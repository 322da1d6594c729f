"""The guided calibration panel driven through its operators, headless: choose OpenCV's chessboard
images, calibrate, step through the detections, accept into a set-up file; bad input reported and
nothing written."""
import glob
import json
import os

import bpy
import numpy as np
import pytest

import semtwin

from conftest import REFERENCE, ROOT

CHESSBOARDS = os.path.join(ROOT, "tests", "data", "opencv-chessboards")


def station_at_640x480(tmp_path):
    with open(REFERENCE, encoding="utf-8") as f:
        doc = json.load(f)
    doc["camera"]["resolution"] = [640, 480]
    path = tmp_path / "station.json"
    path.write_text(json.dumps(doc, indent=2))
    return path


def test_calibrate_see_detections_and_accept(addon, tmp_path):
    setup = station_at_640x480(tmp_path)
    scene = bpy.context.scene
    scene.semtwin_setup_path = str(setup)
    s = scene.semtwin_calibration
    s.images = os.path.join(CHESSBOARDS, "left*.jpg")
    s.board, s.square_mm = "9x6", 25.0
    s.record_path = str(tmp_path / "camera.json")
    s.output_setup = str(tmp_path / "calibrated.json")
    assert bpy.ops.semtwin.calibrate() == {"FINISHED"}
    record = json.loads(s.result)
    assert len(record["views_used"]) == 13
    assert bpy.ops.semtwin.calibration_view(step=1) == {"FINISHED"}
    assert s.view == 1
    view = bpy.data.images["semtwin calibration view"]
    assert tuple(view.size) == (640, 480)
    pixels = np.empty(640 * 480 * 4, np.float32)
    view.pixels.foreach_get(pixels)
    rgb = pixels.reshape(480, 640, 4)[..., :3]
    # The drawn corners are coloured; the grey photograph alone has R == G == B everywhere.
    assert (np.ptp(rgb, axis=2) > 0.3).sum() > 200
    before = setup.read_bytes()
    assert bpy.ops.semtwin.calibration_accept() == {"FINISHED"}
    assert setup.read_bytes() == before  # the chosen set-up is not edited: a new file is written
    calibrated = semtwin.load_setup(str(tmp_path / "calibrated.json"))
    np.testing.assert_allclose(calibrated.camera.K, record["K"], rtol=1e-12)
    assert scene.semtwin_setup_path == str(tmp_path / "calibrated.json")
    assert json.loads((tmp_path / "camera.json").read_text())["rms_px"] == record["rms_px"]


def test_too_few_views_is_reported_and_nothing_written(addon, tmp_path):
    setup = station_at_640x480(tmp_path)
    scene = bpy.context.scene
    scene.semtwin_setup_path = str(setup)
    s = scene.semtwin_calibration
    s.images = ",".join(sorted(glob.glob(os.path.join(CHESSBOARDS, "left*.jpg")))[:3])
    with pytest.raises(RuntimeError, match="too few views"):
        bpy.ops.semtwin.calibrate()
    with pytest.raises(RuntimeError, match="run the calibration first"):
        bpy.ops.semtwin.calibration_accept()
    assert sorted(os.listdir(tmp_path)) == ["station.json"]
