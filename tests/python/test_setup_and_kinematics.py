"""The set-up and kinematics API as Python sees it: dicts of joint values, numpy poses, ValueError."""
import json
import os

import numpy as np
import pytest

import semtwin
from semtwin.joint_args import parse_joint_assignments

from conftest import ROOT

REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")


@pytest.fixture(scope="module")
def setup():
    return semtwin.load_setup(REFERENCE)


def test_reference_camera_and_marker(setup):
    cam = setup.camera
    assert (cam.width, cam.height, cam.focal_length_mm, cam.frame_rate_hz) == (604, 576, 8.5, 50)
    np.testing.assert_allclose(cam.K, [[8.5 / 0.0083, 0, 301.5], [0, 8.5 / 0.0083, 287.5], [0, 0, 1]])
    np.testing.assert_allclose(cam.sensor_size_mm, [604 * 0.0083, 576 * 0.0083])
    assert setup.marker.cube_top_centres.shape == (9, 3)
    np.testing.assert_allclose(setup.marker.plate_corners[2], [5, 5, 0])


def test_forward_kinematics_in_python(setup):
    kin = semtwin.KinematicTree(setup)
    poses = kin.forward({"stage.x": 15.0})
    np.testing.assert_allclose(poses["marker"][:3, 3], [2.5, 0.0, -15.0], atol=1e-12)
    assert poses["left.tip"].shape == (4, 4)
    # The camera looks at the marker's home position.
    cam = kin.chamber_from_camera({})
    to_marker = kin.chamber_from_frame("marker", {})[:3, 3] - cam[:3, 3]
    np.testing.assert_allclose(cam[:3, 2], to_marker / np.linalg.norm(to_marker), atol=1e-12)
    assert 95 < np.linalg.norm(to_marker) < 105  # the marker at about 10 cm, as in the paper


def test_stage_inverse_kinematics_round_trip(setup):
    kin = semtwin.KinematicTree(setup)
    truth = kin.validate({"stage.x": 3.0, "stage.y": 20.0, "stage.z": 9.0, "stage.rz": 200.0, "stage.tilt": 30.0})
    target = kin.chamber_from_frame("marker", truth)
    values, result = kin.solve_inverse_kinematics("marker", target, ["stage.x", "stage.y", "stage.z", "stage.rz", "stage.tilt"])
    for name in ("stage.x", "stage.y", "stage.z", "stage.rz", "stage.tilt"):
        assert values[name] == pytest.approx(truth[name], abs=1e-9)
    assert result.converged and result.position_error_mm < 1e-9


def test_bad_values_raise_value_error(setup):
    kin = semtwin.KinematicTree(setup)
    with pytest.raises(ValueError, match="stage.z"):
        kin.check({"stage.z": 2.0})
    with pytest.raises(ValueError, match="unknown joint"):
        kin.forward({"stage.q": 2.0})
    with pytest.raises(ValueError, match="unknown frame"):
        kin.chamber_from_frame("nowhere", {})


def test_malformed_setup_files_name_the_field(tmp_path):
    with open(REFERENCE, encoding="utf-8") as f:
        doc = json.load(f)
    doc["camera"]["resolution"] = [604, -576]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"bad.json: camera.resolution\[1\]: expected a positive integer"):
        semtwin.load_setup(str(path))
    with pytest.raises(ValueError, match="cannot read"):
        semtwin.load_setup(str(tmp_path / "missing.json"))


def test_joint_assignments_parse_and_refuse():
    assert parse_joint_assignments("stage.x=12.5, stage.tilt=10") == {"stage.x": 12.5, "stage.tilt": 10.0}
    assert parse_joint_assignments("") == {}
    for bad in ("stage.x", "stage.x=abc", "=3", "stage.x=1,stage.x=2"):
        with pytest.raises(ValueError):
            parse_joint_assignments(bad)


def test_semtwin_imports_without_bpy():
    import sys

    assert "bpy" not in sys.modules
