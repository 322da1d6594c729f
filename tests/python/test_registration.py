"""Registering the camera at a known configuration: a bias of the measured marker pose that is the
same at every configuration (as the mapping's is along the line of sight) is taken out, so the
stage's joints round to their true steps."""
import os

import numpy as np
import pytest

import semtwin
from semtwin.registration import CameraRegistration

from conftest import ROOT

REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
MARKER_JOINTS = ("stage.x", "stage.y", "stage.z", "stage.rz", "stage.tilt")


@pytest.fixture(scope="module")
def kin():
    return semtwin.KinematicTree(semtwin.load_setup(REFERENCE))


def _camera_from_marker(kin, joints):
    return kin.camera_from_frame("marker", joints)


def _bias():
    """18 um along the line of sight, 1-2 um across, 0.01 degrees: the size of the mapping's own."""
    b = np.eye(4)
    a = np.radians(0.01)
    b[:3, :3] = [[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]
    b[:3, 3] = [0.001, -0.002, 0.018]
    return b


def test_a_common_bias_is_taken_out_and_the_joints_round_to_the_truth(kin):
    home = kin.home()
    bias = _bias()
    registration = CameraRegistration.at_known_configuration(kin, home, bias @ _camera_from_marker(kin, home))
    np.testing.assert_allclose(registration.correction, np.linalg.inv(bias), atol=1e-9)
    measured_home = bias @ _camera_from_marker(kin, home)
    np.testing.assert_allclose(registration.offset_mm,
                               _camera_from_marker(kin, home)[:3, 3] - measured_home[:3, 3], atol=1e-12)
    moves = [{"stage.x": 13.0}, {"stage.y": 13.0}, {"stage.z": 15.5}, {"stage.rz": 2.0}, {"stage.tilt": 2.0}]
    off_without = 0
    for move in moves:
        truth = kin.validate(move)
        measured = bias @ _camera_from_marker(kin, truth)
        corrected = registration.joints(measured, seed=truth)
        for j in MARKER_JOINTS:
            assert corrected[j] == pytest.approx(truth[j], abs=1e-9), (move, j)
        target = kin.chamber_from_camera(truth) @ measured
        uncorrected, _ = kin.solve_inverse_kinematics("marker", target, kin.joints_moving("marker"), seed=truth)
        off_without += any(abs(uncorrected[j] - truth[j]) > 1e-9 for j in MARKER_JOINTS)
    assert off_without == len(moves)  # the bias alone moves some joint a step at every position


def test_a_bad_registration_is_refused(kin):
    home = kin.home()
    with pytest.raises(ValueError, match="rigid"):
        CameraRegistration.at_known_configuration(kin, home, np.diag([1.0, 1.0, 2.0, 1.0]))
    with pytest.raises(ValueError, match="4x4"):
        CameraRegistration.at_known_configuration(kin, home, np.eye(3))
    with pytest.raises(ValueError):
        CameraRegistration.at_known_configuration(kin, {"stage.x": 99.0}, _camera_from_marker(kin, home))
