"""scripts/semtwin as a user runs it: real Cycles renders in headless Blender, files on disk."""
import json
import os
import subprocess

import cv2
import numpy as np
import pytest

import semtwin
from conftest import ROOT

SEMTWIN = os.path.join(ROOT, "scripts", "semtwin")


def run_semtwin(*args):
    return subprocess.run([SEMTWIN, *args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "frame.png"
    run = run_semtwin("render", "--joints", "stage.x=12.5,stage.tilt=10", "--out", str(out),
                  "--passes", "index,position,depth", "--samples", "4")
    assert run.returncode == 0, run.stdout + run.stderr
    return out, run.stdout


def test_render_writes_a_grey_image_passes_and_sidecar(rendered):
    out, stdout = rendered
    image = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert image.shape == (576, 604) and image.dtype == np.uint8
    assert "K (pixels" in stdout and "1024.096386" in stdout
    sidecar = json.loads(out.with_suffix(".json").read_text())
    assert sidecar["joints"]["stage.tilt"] == 10.0
    np.testing.assert_allclose(sidecar["K"][0], [8.5 / 0.0083, 0, 301.5])
    for name in ("index", "position", "depth"):
        assert os.path.exists(sidecar["passes"][name]), name


def test_index_pass_masks_the_marker_where_its_position_pass_says(rendered):
    out, _ = rendered
    sidecar = json.loads(out.with_suffix(".json").read_text())
    index = cv2.imread(sidecar["passes"]["index"], cv2.IMREAD_UNCHANGED)
    position = cv2.imread(sidecar["passes"]["position"], cv2.IMREAD_UNCHANGED)[..., ::-1]  # BGR -> xyz
    marker_index = int(next(k for k, v in sidecar["body_of_index"].items() if v == "marker"))
    if index.ndim == 3:
        index = index[..., 0]
    mask = np.rint(index) == marker_index
    assert 2000 < mask.sum() < 20000  # a 10 mm marker at 101 mm: some 70 x 70 px
    # Inside the mask (away from its anti-aliased edge), the chamber positions, taken into the marker
    # frame by the C++ kinematics, lie on the 10 x 10 x 1.96 mm plate or its 1 mm cubes.
    kin = semtwin.KinematicTree(semtwin.load_setup(sidecar["setup"]))
    marker_from_chamber = np.linalg.inv(kin.chamber_from_frame("marker", sidecar["joints"]))
    inner = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    pts = position[inner] @ marker_from_chamber[:3, :3].T + marker_from_chamber[:3, 3]
    assert np.abs(pts[:, :2]).max() < 5.0 + 0.05
    assert pts[:, 2].min() > -1.96 - 0.05 and pts[:, 2].max() < 1.0 + 0.05


def test_same_configuration_renders_the_same_pixels(tmp_path):
    images = []
    for i in range(2):
        out = tmp_path / f"same{i}.png"
        run = run_semtwin("render", "--joints", "stage.rz=45", "--out", str(out), "--samples", "2", "--bit-depth", "16")
        assert run.returncode == 0, run.stderr
        images.append(cv2.imread(str(out), cv2.IMREAD_UNCHANGED))
    assert images[0].dtype == np.uint16
    np.testing.assert_array_equal(images[0], images[1])


def test_out_of_range_joint_is_refused_with_its_limits(tmp_path):
    out = tmp_path / "never.png"
    run = run_semtwin("render", "--joints", "stage.z=1", "--out", str(out))
    assert run.returncode == 2
    assert "joint 'stage.z': 1 mm is outside its limits [3, 28] mm" in run.stderr
    assert not out.exists()


def test_malformed_setup_and_joint_syntax_are_reported(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "bodies": [{"name": "stage"}]}')
    run = run_semtwin("render", "--setup", str(bad), "--out", str(tmp_path / "x.png"))
    assert run.returncode == 2 and "bodies: the first body must be the root, named 'chamber'" in run.stderr
    run = run_semtwin("render", "--joints", "stage.x:3", "--out", str(tmp_path / "x.png"))
    assert run.returncode == 2 and "is not of the form name=value" in run.stderr


def test_follow_registers_the_camera_on_its_first_frames_at_home(tmp_path):
    import shutil

    from conftest import DATA

    replay = os.path.join(DATA, "live_replay")
    frames = tmp_path / "frames"
    frames.mkdir()
    for name in sorted(f for f in os.listdir(replay) if f.endswith(".png"))[:14]:
        shutil.copy(os.path.join(replay, name), frames / name)
    track = tmp_path / "track.csv"
    run = run_semtwin("follow", "--source", str(frames), "--rate", "25", "--register", "10", "--out", str(track))
    assert run.returncode == 0, run.stdout + run.stderr
    assert "camera registered: the marker moved" in run.stdout, run.stdout
    with open(track, encoding="utf-8") as f:
        assert len(f.readlines()) >= 1 + 10  # live: a frame may be dropped on a busy machine, not the ten
    run = run_semtwin("follow", "--source", str(frames), "--register", "-3", "--out", str(tmp_path / "t.csv"))
    assert run.returncode == 2 and "--register -3: give a number of frames" in run.stderr


KEYFRAMES_OF = """
import bpy, sys
frames = set()
for obj in bpy.data.objects:
    if obj.animation_data and obj.animation_data.action:
        for curve in obj.animation_data.action.fcurves:
            if curve.data_path.startswith('["stage.'):
                frames.update(int(round(k.co[0])) for k in curve.keyframe_points)
print("KEYFRAMES", ",".join(str(f) for f in sorted(frames)))
"""


def test_an_interrupted_map_keeps_every_row_so_far_and_their_keyframes(tmp_path):
    import csv
    import signal
    import time

    from conftest import DATA

    track, blend = tmp_path / "track.csv", tmp_path / "track.blend"
    track.write_text("an older track\n")
    run = subprocess.Popen([SEMTWIN, "map", "--frames", os.path.join(DATA, "live_replay"), "--out", str(track),
                            "--save-blend", str(blend)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    partial = str(track) + ".partial"
    def rows_so_far():
        try:
            with open(partial, "rb") as f:
                return f.read().count(b"\n") - 1
        except FileNotFoundError:
            return 0

    for _ in range(600):  # the rows of the first frames (75 in all), then Ctrl-C
        if rows_so_far() >= 5:
            break
        assert track.read_text() == "an older track\n"  # the last good file until the run has its own
        time.sleep(0.05)
    run.send_signal(signal.SIGINT)
    out, err = run.communicate(timeout=120)
    assert run.returncode == 130, out + err
    assert "semtwin: interrupted (SIGINT): the rows so far are written" in err
    assert not os.path.exists(partial)
    with open(track, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert 5 <= len(rows) < 75 and [int(r["frame"]) for r in rows] == list(range(len(rows)))
    assert all(r["time_s"] for r in rows)  # whole rows: the last column group is there too
    shown = subprocess.run(["blender", "--background", "--factory-startup", "-noaudio", "--python-exit-code", "1",
                            str(blend), "--python-expr", KEYFRAMES_OF], capture_output=True, text=True, timeout=120)
    assert shown.returncode == 0, shown.stdout + shown.stderr
    keyframes = next(line for line in shown.stdout.splitlines() if line.startswith("KEYFRAMES")).split()[1]
    assert keyframes == ",".join(str(int(r["frame"]) + 1) for r in rows if r["status"] != "lost")
