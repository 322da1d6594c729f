"""Calibration as the operator runs it: real images (OpenCV's chessboards, ViSP's hand-eye set),
records on disk, set-up files written back and read again by the core; bad input refused with the
set-up left byte for byte as it was."""
import glob
import json
import os
import subprocess

import numpy as np
import pytest

import semtwin
from semtwin import calibration
from conftest import DATA, ROOT

SEMTWIN = os.path.join(ROOT, "scripts", "semtwin")
REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
CHESSBOARDS = os.path.join(DATA, "opencv-chessboards")
EYE_IN_HAND = os.path.join(DATA, "visp-handeye", "eye-in-hand")


@pytest.fixture(scope="module")
def left_record():
    images = sorted(glob.glob(os.path.join(CHESSBOARDS, "left*.jpg")))
    # OpenCV's sample's corner window, as the published figures were made (docs/calibration.md)
    return calibration.intrinsics(images, (9, 6), 25.0, corner_window=11)


def setup_copy(tmp_path, **camera_changes):
    with open(REFERENCE, encoding="utf-8") as f:
        doc = json.load(f)
    doc["camera"].update(camera_changes)
    path = tmp_path / "station.json"
    path.write_text(json.dumps(doc, indent=2))
    return path


def test_intrinsics_record_has_what_the_issue_asks(left_record):
    r = left_record
    K = np.asarray(r["K"])
    assert K.shape == (3, 3) and len(r["distortion"]) == 5
    assert len(r["views_used"]) == 13 and not r["views_without_board"]
    assert set(r["sigma"]) == {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"}
    # ViSP's published calibration of these images: px 537.0, py 537.4, u0 344.1, v0 235.2, 0.434 px.
    np.testing.assert_allclose([K[0, 0], K[1, 1], K[0, 2], K[1, 2]], [537.0, 537.4, 344.1, 235.2], rtol=0.01)
    assert abs(r["rms_px"] - 0.434) < 0.05
    assert all(0 < v < 0.02 * abs(K[0, 0]) for k, v in r["sigma"].items() if k in ("fx", "fy"))
    assert all(len(d["corners_px"]) == 54 for d in r["detections"])


def test_intrinsics_written_back_into_a_setup_the_core_reads(tmp_path, left_record):
    original = setup_copy(tmp_path, resolution=[640, 480])
    out = tmp_path / "calibrated.json"
    calibration.apply_to_setup(str(original), left_record, str(out))
    setup = semtwin.load_setup(str(out))
    np.testing.assert_allclose(setup.camera.K, left_record["K"], rtol=1e-12)
    np.testing.assert_allclose(setup.camera.distortion, left_record["distortion"], rtol=1e-12)
    record = json.loads(out.read_text())["camera"]["calibration"]["intrinsics"]
    assert record["date"] == left_record["date"] and record["rms_px"] == left_record["rms_px"]
    assert [os.path.basename(s) for s in record["sources"]][:2] == ["left01.jpg", "left02.jpg"]
    assert "fx" in record["sigma"]


def test_a_setup_at_another_resolution_is_refused_and_left_untouched(tmp_path, left_record):
    original = setup_copy(tmp_path)  # 604 x 576, the images are 640 x 480
    before = original.read_bytes()
    with pytest.raises(ValueError, match="calibrated at 640x480 px but the set-up's camera is 604x576"):
        calibration.apply_to_setup(str(original), left_record, str(original))
    assert original.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["station.json"]  # no half-written file either


def test_extrinsics_written_back_put_the_camera_where_the_record_says(tmp_path):
    original = setup_copy(tmp_path)
    kin = semtwin.KinematicTree(semtwin.load_setup(str(original)))
    moved = np.asarray(kin.chamber_from_camera(kin.home()))
    turn = calibration.rotation_from_vector(np.radians([0.7, -1.2, 2.1]))
    moved[:3, :3] = turn @ moved[:3, :3]
    moved[:3, 3] += [1.5, -2.25, 0.75]
    record = {"kind": "extrinsics", "date": calibration.now_utc(), "mounting": "camera_fixed",
              "chamber_from_camera": moved.tolist(), "views_used": ["a.png", "b.png", "c.png"], "rms_px": 0.2}
    out = calibration.apply_to_setup(str(original), record, str(tmp_path / "moved.json"))
    kin2 = semtwin.KinematicTree(semtwin.load_setup(out))
    np.testing.assert_allclose(kin2.chamber_from_camera(kin2.home()), moved, atol=1e-9)


def test_response_fitted_on_camera_model_frames_and_written_back(tmp_path):
    import cv2

    encoded = cv2.imread(os.path.join(DATA, "marker_render_604x576.png"), cv2.IMREAD_GRAYSCALE)
    radiance = ((encoded / 255.0) ** 2.2).astype(np.float32)
    exposures = [0.5, 1, 2, 4, 8, 16]
    frames = [semtwin.simulate_ir_capture(radiance, seed=k, gain=e, gamma=0.55) for k, e in enumerate(exposures)]
    r = calibration.response(frames, exposures)
    assert abs(r["gamma"] - 0.55) < 0.02 and 0 < r["sigma"]["gamma"] < 0.02
    out = calibration.apply_to_setup(str(setup_copy(tmp_path)), r, str(tmp_path / "response.json"))
    semtwin.load_setup(out)  # the core reads it
    camera = json.loads(open(out, encoding="utf-8").read())["camera"]
    assert camera["response"] == {"gamma": r["gamma"]}
    assert camera["calibration"]["response"]["exposures"] == exposures


def test_lens_remap_round_trip_keeps_the_frame():
    import cv2

    frame = cv2.imread(os.path.join(DATA, "marker_render_604x576.png"), cv2.IMREAD_GRAYSCALE).astype(np.float32)
    setup = semtwin.load_setup(REFERENCE)
    K, d = np.asarray(setup.camera.K), [-0.2, 0.05, 1e-3, 0, 0]
    back = semtwin._native.undistort_image(semtwin._native.distort_image(frame, K, d), K, d)
    inner = (slice(100, 476), slice(100, 504))
    assert np.median(np.abs(back[inner] - frame[inner])) < 2.0
    with pytest.raises(ValueError, match="distortion: expected 5 values"):
        semtwin._native.distort_image(frame, K, [0.1])


def run_semtwin(*args):
    return subprocess.run([SEMTWIN, *args], capture_output=True, text=True, timeout=300)


def test_cli_extrinsics_on_visps_eye_in_hand_set(tmp_path):
    out = tmp_path / "eye_in_hand.json"
    run = run_semtwin("calibrate", "extrinsics", "--images", os.path.join(EYE_IN_HAND, "franka_image-*.png"),
                      "--poses", os.path.join(EYE_IN_HAND, "franka_pose_rPe_*.yaml"), "--mounting", "camera_on_hand",
                      "--intrinsics", os.path.join(EYE_IN_HAND, "franka_camera.xml"), "--board", "9x6",
                      "--square-mm", "23.6", "--out", str(out))
    assert run.returncode == 0, run.stdout + run.stderr
    r = json.loads(out.read_text())
    visp = [57.7152, -33.92489, -42.2769]  # ViSP's eMc for these files, mm
    # The closed-form start solves ViSP's problem; the refinement fits the corners (docs/calibration.md).
    assert np.linalg.norm(np.asarray(r["start"]["hand_from_camera"])[:3, 3] - visp) < 1.0
    assert np.linalg.norm(np.asarray(r["hand_from_camera"])[:3, 3] - visp) < 10.0
    assert len(r["views_used"]) == 8 and "sigma_camera" in r
    assert "hand_from_camera: xyz" in run.stdout


def test_cli_wrong_board_says_what_to_do_and_leaves_the_setup_alone(tmp_path):
    setup = setup_copy(tmp_path, resolution=[640, 480])
    before = setup.read_bytes()
    out = tmp_path / "camera.json"
    run = run_semtwin("calibrate", "intrinsics", "--images", os.path.join(CHESSBOARDS, "left0*.jpg"),
                      "--board", "8x6", "--square-mm", "25", "--setup", str(setup), "--out", str(out),
                      "--write-setup", str(setup))
    assert run.returncode == 2, run.stdout + run.stderr
    # The detector finds an 8x6 part of the 9x6 board in some images; the board continues past it.
    assert "wrong board size: in " in run.stderr and "left0" in run.stderr
    assert "continues past the 8x6 inner corners given (it has more columns)" in run.stderr
    assert "--board COLUMNSxROWS" in run.stderr
    assert setup.read_bytes() == before and not out.exists()


def test_cli_station_pose_from_twin_renders_recovers_the_true_camera(tmp_path):
    """The closed check's renders (tests/data/twin-calibration: a known distorted camera, a board on
    the stage at 16 configurations): intrinsics from the images, then the camera's pose with the
    intrinsics refined through the stage's joints, written back; the written set-up's camera is the
    true one within the issue's bounds (0.2 %, 0.1 mm, 0.05 deg)."""
    twin = os.path.join(DATA, "twin-calibration")
    truth = semtwin.load_setup(os.path.join(twin, "board_setup.json"))
    kin = semtwin.KinematicTree(truth)
    true_pose = np.asarray(kin.chamber_from_camera(kin.home()))
    images = sorted(glob.glob(os.path.join(twin, "board_*.png")))
    camera_json = calibration.write_json(str(tmp_path / "camera.json"), calibration.intrinsics(images, (9, 6), 2.5))
    # The set-up to calibrate: the same chamber with the reference camera's datasheet values.
    with open(os.path.join(twin, "board_setup.json"), encoding="utf-8") as f:
        doc = json.load(f)
    with open(REFERENCE, encoding="utf-8") as f:
        reference = json.load(f)
    doc["camera"] = reference["camera"]
    mount = next(j for j in doc["joints"] if j["name"] == "chamber.camera_mount")
    mount["origin"] = next(j for j in reference["joints"] if j["name"] == "chamber.camera_mount")["origin"]
    station = tmp_path / "station.json"
    station.write_text(json.dumps(doc, indent=1))
    run = run_semtwin("calibrate", "extrinsics", "--setup", str(station), "--images", os.path.join(twin, "board_*.png"),
                      "--joints", os.path.join(twin, "joints.csv"), "--stage-body", "calibration_board",
                      "--board", "9x6", "--square-mm", "2.5", "--intrinsics", camera_json, "--refine-intrinsics",
                      "--out", str(tmp_path / "pose.json"), "--write-setup", str(tmp_path / "calibrated.json"))
    assert run.returncode == 0, run.stdout + run.stderr
    calibrated = semtwin.load_setup(str(tmp_path / "calibrated.json"))
    np.testing.assert_allclose(np.asarray(calibrated.camera.K)[[0, 1, 0, 1], [0, 1, 2, 2]],
                               np.asarray(truth.camera.K)[[0, 1, 0, 1], [0, 1, 2, 2]], rtol=0.002)
    kin2 = semtwin.KinematicTree(calibrated)
    pose = np.asarray(kin2.chamber_from_camera(kin2.home()))
    assert np.linalg.norm(pose[:3, 3] - true_pose[:3, 3]) < 0.1
    turn = pose[:3, :3].T @ true_pose[:3, :3]
    assert np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))) < 0.05
    record = json.loads((tmp_path / "calibrated.json").read_text())["camera"]["calibration"]["extrinsics"]
    assert len(record["sources"]) == 16 and record["rms_px"] < 0.2
