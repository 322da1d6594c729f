"""The live engine from Python: following a recorded folder as a camera would deliver it, the
track it writes, what it refuses, and the native renderer's API."""
import csv
import os
import shutil
import time

import cv2
import numpy as np
import pytest

import semtwin
from semtwin import _native, conventions, live, trajectories

from conftest import DATA, ROOT

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
REPLAY = os.path.join(DATA, "live_replay")


def test_following_a_recording_maps_every_frame_near_the_truth(tmp_path):
    out = tmp_path / "track.csv"
    results, stats = live.follow(SETUP, REPLAY, str(out), rate=50, progress=False, say=lambda *a: None)
    _, truth = trajectories.read_truth(os.path.join(REPLAY, "truth.csv"))
    n = len(truth["stage.x"])
    assert stats["received"] == n and stats["mapped"] + stats["dropped"] == n
    assert stats["lost"] == 0 and stats["mapped"] >= 0.9 * n
    with open(out, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == stats["mapped"]
    # The old columns first, in their order; then the live ones.
    header = list(rows[0].keys())
    assert header[:2] == ["frame", "status"] and header[7:10] == ["reprojection_px", "matches", "inliers"]
    assert header[10:13] == ["time_s", "latency_ms", "message"]
    assert header[13:] == [f"sigma.{j}" for j in header[2:7]]
    errors = []
    for row in rows:
        i = int(row["frame"])
        errors.append([float(row[j]) - truth[j][i] for j in ("stage.x", "stage.y", "stage.z")])
        assert float(row["latency_ms"]) > 0 and float(row["sigma.stage.x"]) > 0
        assert row["status"] == "tracked" or row["message"]  # a doubt always says why
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    # Single frames through the camera model, a painter other than the references' (docs/live.md).
    assert np.all(rms < 0.3), rms
    times = [float(r["time_s"]) for r in rows]
    assert times == sorted(times) and times[-1] - times[0] > 0.6 * (n - 1) / 50


def first_frames(tmp_path, n):
    """The recording's first n frames in a folder of their own."""
    folder = tmp_path / "frames"
    folder.mkdir()
    for name in sorted(f for f in os.listdir(REPLAY) if f.endswith(".png"))[:n]:
        shutil.copy(os.path.join(REPLAY, name), folder / name)
    return folder


def test_lossless_batch_maps_in_order_with_no_drop(tmp_path):
    results, stats = live.follow(SETUP, str(first_frames(tmp_path, 12)), str(tmp_path / "t.csv"), rate="fast",
                                 lossless=True, progress=False, say=lambda *a: None)
    assert stats["dropped"] == 0 and [r["frame"] for r in results] == list(range(stats["received"]))


def test_registering_at_home_removes_the_bias_the_twin_cannot_know(tmp_path):
    """The recording stands at home for its first half second: those frames register the camera.
    The painter and camera model differ from the twin's references (a bias along the line of
    sight); after registration the frames that follow, moving, sit nearer the truth."""
    frames = first_frames(tmp_path, 40)
    _, truth = trajectories.read_truth(os.path.join(REPLAY, "truth.csv"))
    home = _native.KinematicTree(_native.load_setup(SETUP)).home()
    assert all(abs(truth[j][k] - home[j]) < 1e-9 for j in truth for k in range(10))
    bias = {}
    for register in (0, 10):
        results, stats = live.follow(SETUP, str(frames), str(tmp_path / f"t{register}.csv"), rate="fast",
                                     lossless=True, register_frames=register, progress=False, say=lambda *a: None)
        assert len(results) == 40 and all(r["message"] for r in results if r["status"] == "lost")
        later = [r for r in results if r["frame"] >= 10 and r["status"] != "lost"]
        assert len(later) >= 28  # a single frame's matches may fail: the jump gate loses it
        bias[register] = np.array([np.mean([r["joints"][j] - truth[j][r["frame"]] for r in later])
                                   for j in ("stage.x", "stage.y", "stage.z")])
    assert stats["registered"] and stats["registration_frames_left"] == 0
    offset = np.array(stats["registration_offset_mm"])
    assert abs(offset[2]) > 3 * max(abs(offset[0]), abs(offset[1])), offset  # along the line of sight
    assert np.linalg.norm(bias[10]) < 0.5 * np.linalg.norm(bias[0]), bias
    assert "camera registered" in live.registration_line(stats)
    engine = live.open_engine(SETUP)
    with pytest.raises(ValueError, match="frame"):
        engine.register_at({}, 0)
    with pytest.raises(ValueError, match="stage.tilt"):
        engine.register_at({"stage.tilt": 90.0}, 5)


def test_bad_sources_rates_and_outputs_are_refused_with_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        live.follow(SETUP, str(tmp_path / "missing"), str(tmp_path / "t.csv"), progress=False)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="holds no images"):
        live.follow(SETUP, str(empty), str(tmp_path / "t.csv"), progress=False)
    with pytest.raises(ValueError, match="no such device"):
        live.follow(SETUP, "/dev/video77", str(tmp_path / "t.csv"), progress=False)
    with pytest.raises(ValueError, match="rate"):
        live.follow(SETUP, REPLAY, str(tmp_path / "t.csv"), rate="quick", progress=False)
    with pytest.raises(ValueError, match="rate"):
        live.follow(SETUP, REPLAY, str(tmp_path / "t.csv"), rate=-3, progress=False)
    with pytest.raises(ValueError, match="cannot write"):
        live.follow(SETUP, REPLAY, "/proc/semtwin/track.csv", progress=False)
    with pytest.raises(ValueError, match="duration"):
        live.follow(SETUP, REPLAY, str(tmp_path / "t.csv"), duration=0, progress=False)


def test_a_recording_with_broken_frames_loses_them_and_keeps_the_last_good_state(tmp_path):
    frames = first_frames(tmp_path, 9)
    names = sorted(n for n in os.listdir(frames) if n.endswith(".png"))
    with open(frames / names[5], "wb") as f:
        f.write(b"\x89PNG truncated")
    small = np.zeros((100, 120), np.uint8)
    import cv2

    cv2.imwrite(str(frames / names[6]), small)
    results, stats = live.follow(SETUP, str(frames), str(tmp_path / "t.csv"), rate="fast", lossless=True,
                                 progress=False, say=lambda *a: None)
    assert results[5]["status"] == "lost" and names[5] in results[5]["message"]
    assert results[6]["status"] == "lost" and "120x100" in results[6]["message"]
    assert results[6]["joints"] == results[4]["joints"]  # the twin did not move
    assert results[7]["status"] != "lost"
    with open(tmp_path / "t.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert rows[5]["stage.x"] == "" and rows[5]["message"]


def test_pushed_frames_and_the_newest_frame_kept_for_the_picture():
    setup = _native.load_setup(SETUP)
    engine = live.open_engine(setup)
    assert engine.latest() is None and engine.latest_frame() is None
    engine.start()
    with pytest.raises(ValueError, match="uint8, uint16 or float32"):
        engine.push(np.zeros((576, 604), np.int64))
    import cv2

    frame = cv2.imread(os.path.join(REPLAY, "frame_0000.png"), cv2.IMREAD_GRAYSCALE)
    engine.push(frame, "first")
    engine.stop()
    r = engine.latest()
    assert r is not None and r["name"] == "first" and r["status"] != "lost"
    assert engine.latest(after=r["sequence"]) is None
    assert r["outline_px"].shape == (8 * 10, 2)  # the plate and nine cubes, 8 corners each
    np.testing.assert_array_equal(engine.latest_frame(), frame)


def test_the_native_renderer_refuses_what_it_cannot_render():
    setup = _native.load_setup(SETUP)
    renderer = semtwin.IrRenderer(setup)
    with pytest.raises(ValueError, match="stage.z"):
        renderer.render({"stage.z": 1.0})
    with pytest.raises(ValueError, match="region"):
        renderer.render({}, region=(0, 0, 2000, 10))
    with pytest.raises(ValueError, match="options"):
        semtwin.IrRenderer(setup, pixel_samples=0)
    image, mask, box = renderer.render({})
    assert image.shape == (576, 604) and mask.shape == image.shape and mask.sum() > 5000
    assert image[0, 0] == 0 and renderer.marker_box({}) == box


def mapped_against_a_reference_at(start, pull, frames=8):
    """The recording's first frames (the stage at home) mapped one by one against a reference
    rendered at `start`, which stays (no drift renders a new one), the motion filter off; the
    engine's stats and the mean of each joint's error."""
    import cv2

    setup = _native.load_setup(SETUP)
    engine = _native.LiveEngine(setup, start, filter=False, reference_drift_mm=1e3, reference_drift_deg=1e3,
                                reference_pull=pull)
    engine.start()
    began = time.perf_counter()
    while pull and engine.stats()["reference_pull"].size == 0 and time.perf_counter() - began < 120:
        time.sleep(0.05)
    results = []
    for i in range(frames):
        engine.push(cv2.imread(os.path.join(REPLAY, f"frame_{i:04d}.png"), cv2.IMREAD_GRAYSCALE), index=i)
        while engine.latest(len(results)) is None:
            time.sleep(0.002)
        results.append(engine.latest(len(results)))
    stats = engine.stats()
    engine.stop()
    home = _native.KinematicTree(setup).home()
    good = [r for r in results if r["status"] != "lost"]
    assert len(good) >= frames - 1
    return stats, {j: np.mean([(r["joints"][j] - home[j] + 180) % 360 - 180 for r in good]) for j in home
                   if j.startswith("stage.")}


def test_a_reference_off_in_tilt_no_longer_pulls_the_mapped_tilt_towards_it():
    """A reference 2 deg off in tilt pulls the mapped tilt 0.4 deg towards it (a whole 0.5 deg step
    once snapped): the engine measures that pull on the twin in its first seconds and takes it out
    of every frame. The reference set-up's pull: 0.2 of the offset, tilt on tilt."""
    start = {"stage.tilt": 2.0}
    _, uncorrected = mapped_against_a_reference_at(start, pull=False)
    stats, corrected = mapped_against_a_reference_at(start, pull=True)
    joints = _native.LiveEngine(_native.load_setup(SETUP), {}, lossless=True).solved_joints
    pull = stats["reference_pull"]
    tilt = joints.index("stage.tilt")
    assert pull.shape == (5, 5) and 0.1 < pull[tilt, tilt] < 0.3, pull
    assert abs(uncorrected["stage.tilt"]) >= 0.25, uncorrected  # a step off
    assert abs(corrected["stage.tilt"]) < 0.1, corrected


def test_frames_of_a_still_pose_share_one_render_and_differ_by_the_cameras_noise(tmp_path):
    setup = semtwin.load_setup(SETUP)
    home = _native.KinematicTree(setup).home()
    moved = dict(home, **{"stage.x": home["stage.x"] + 0.2})
    paths = trajectories.render_frames(setup, [home, dict(home), moved], str(tmp_path), seed=3)
    a, b, c = (cv2.imread(p, cv2.IMREAD_GRAYSCALE) for p in paths)
    # The second frame is the first's render (reused) through the camera with its own noise seed:
    # exactly what a fresh render of that pose gives.
    painter = _native.IrRenderer(setup, **trajectories.PAINTER)
    image, _, _ = painter.render(home, region=painter.marker_box(home, 90))
    fresh = _native.simulate_ir_capture(conventions.linear_from_srgb(image), seed=3 * 100000 + 2, **trajectories.CAMERA)
    assert np.array_equal(b, fresh)
    assert not np.array_equal(a, b)
    # The moved pose is another scene: its edges differ well beyond the noise (9 x 9 means).
    smooth = lambda x, y: np.abs(cv2.blur(x.astype(np.float32) - y.astype(np.float32), (9, 9))).max()
    assert smooth(a, c) > 2 * smooth(a, b)
    with open(os.path.join(str(tmp_path), "truth.csv"), encoding="utf-8") as f:
        assert len(list(csv.reader(f))) == 4
    with pytest.raises(ValueError, match="painter 'glossy': expected one of coarse, fine"):
        trajectories.render_frames(setup, [home], str(tmp_path / "x"), painter="glossy")
