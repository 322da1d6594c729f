"""The bad-input matrix (docs/reliability.md): every public entry point fed each class of bad
input must raise an error that names the input and says what is wrong, and leave its state (the
engine, the collision world, the outputs) as it was. Each row of a table below is one line of
the document's table."""
import json
import math
import os
import re
import stat

import numpy as np
import pytest

import semtwin
from semtwin import joint_args, live
from conftest import DATA, ROOT

REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
REPLAY = os.path.join(DATA, "live_replay")
SETUP = semtwin.load_setup(REFERENCE)
K = np.array([[1024.1, 0, 301.5], [0, 1024.1, 287.5], [0, 0, 1.0]])
SQUARE = np.array([[-5, -5, 0], [5, -5, 0], [5, 5, 0], [-5, 5, 0], [0, 0, 0], [2, -3, 0]], float)


def reference_doc():
    with open(REFERENCE) as f:
        return json.load(f)


def project(points, R=np.eye(3), t=(0, 0, 100.0)):
    camera = points @ R.T + np.asarray(t)
    uv = camera @ K.T
    return uv[:, :2] / uv[:, 2:]


def edited(change):
    doc = reference_doc()
    change(doc)
    return json.dumps(doc)


def joint(doc, name):
    return next(j for j in doc["joints"] if j["name"] == name)


# ---- the set-up description ------------------------------------------------------------------------
# (what is wrong, the document's text, the message's required part)
SETUP_CASES = [
    ("empty document", "", r"hostile\.json: not valid JSON"),
    ("not an object", "[1, 2, 3]", r"<top>: expected an object, got an array"),
    ("not UTF-8", b'{"name": "\xff\xfe"}'.decode("latin-1"), r"hostile\.json"),
    ("missing field", edited(lambda d: d.pop("camera")), r"missing required field 'camera'"),
    ("unknown field", edited(lambda d: d.update(colour=1)), r"unknown field 'colour'"),
    ("wrong type", edited(lambda d: joint(d, "stage.x").update(limits="0..25")),
     r"joints\[\d+\]\.limits: expected an array, got a string"),
    ("min > max", edited(lambda d: joint(d, "stage.x").update(limits=[25, 0])),
     r"joints\[\d+\]\.limits: lower limit must be below the upper limit"),
    ("home outside the limits", edited(lambda d: joint(d, "stage.x").update(home=30)),
     r"joints\[\d+\]\.home: home value 30\.0+ lies outside the limits"),
    ("step beyond the range", edited(lambda d: joint(d, "stage.x").update(step=100)),
     r"step is larger than the joint's range"),
    ("zero axis", edited(lambda d: joint(d, "stage.x").update(axis=[0, 0, 0])), r"axis must not be zero"),
    ("cycle in the joint tree", edited(lambda d: (joint(d, "chamber.column").update(parent="ir_camera"),
                                                   joint(d, "chamber.camera_mount").update(parent="column"))),
     r"the joints form a loop that never reaches the chamber"),
    ("duplicate joint names", edited(lambda d: joint(d, "stage.y").update(name="stage.x")),
     r"duplicate joint name 'stage\.x'"),
    ("duplicate body names", edited(lambda d: d["bodies"][2].update(name="column")), r"duplicate body name 'column'"),
    ("unknown joint type", edited(lambda d: joint(d, "stage.x").update(type="helical")),
     r"unknown joint type 'helical' \(expected fixed, prismatic or revolute\)"),
    ("unknown shape type", edited(lambda d: d["bodies"][1]["shapes"][0].update(type="torus")),
     r"unknown shape type 'torus'"),
    ("unknown body named", edited(lambda d: joint(d, "stage.x").update(parent="nowhere")),
     r"parent: no body named 'nowhere'"),
    ("NaN is not JSON", REFERENCE and '{"name": NaN}', r"not valid JSON"),
    ("number overflowing to infinity", edited(lambda d: None).replace('"focal_length_mm": 8.5', '"focal_length_mm": 1e999'),
     r"hostile\.json: not valid JSON: .*number overflow parsing '1e999'"),
    ("pose overflowing", edited(lambda d: joint(d, "chamber.camera_mount").update(
        origin={"eye": [-1e308, 0, 0], "target": [1e308, 0, 0]})), r"origin: the pose is not finite"),
    ("negative resolution", edited(lambda d: d["camera"].update(resolution=[-604, 576])),
     r"camera\.resolution\[0\]: expected a positive integer"),
    ("huge resolution", edited(lambda d: d["camera"].update(resolution=[100000, 100000])),
     r"camera\.resolution: 100000x100000 is more than 32 megapixels"),
    ("huge marker grid", edited(lambda d: d["marker"].update(plate=[1e9, 1e9, 1], cubes={"rows": 5000, "cols": 5000,
                                                                                          "size": 1})),
     r"marker\.cubes\.rows: more than 100 rows"),
    ("huge document", '{"name": "' + "x" * (5 << 20) + '"}', r"more than the 4 MiB"),
    ("deeply nested document", '{"name": "n", "description": ' + "[" * 100000 + "]" * 100000 + "}",
     r"missing required field 'bodies'"),
    ("mesh file missing", edited(lambda d: d["bodies"][1]["shapes"].append({"type": "mesh", "file": "gone.stl"})),
     r"shapes\[\d+\]\.file: mesh file not found: .*gone\.stl"),
    ("mesh of another format", edited(lambda d: d["bodies"][1]["shapes"].append({"type": "mesh", "file": "a.step"})),
     r"mesh files must be \.stl, \.obj or \.ply, got '\.step'"),
]


@pytest.mark.parametrize("what,text,message", SETUP_CASES, ids=[c[0] for c in SETUP_CASES])
def test_setup_documents(what, text, message):
    with pytest.raises(ValueError, match=message):
        semtwin.parse_setup(text, os.path.join(ROOT, "scenes"), "hostile.json")


def test_setup_files(tmp_path):
    with pytest.raises(ValueError, match=r"/nonexistent\.json: cannot read the set-up file"):
        semtwin.load_setup(str(tmp_path / "nonexistent.json"))
    with pytest.raises(ValueError, match=r"is a folder, not a set-up file"):
        semtwin.load_setup(str(tmp_path))
    binary = tmp_path / "binary.json"
    binary.write_bytes(b'{"name": "\xc3\x28"}')  # invalid UTF-8 inside a string
    with pytest.raises(ValueError, match=r"binary\.json: not valid JSON: .*invalid string"):
        semtwin.load_setup(str(binary))
    with pytest.raises(TypeError):
        semtwin.load_setup(None)


def test_error_messages_holding_bytes_that_are_not_utf8_still_reach_python(tmp_path):
    # The parser quotes the bytes it stopped at: those must not turn the ValueError into a
    # UnicodeDecodeError on the way to Python (regression: they did).
    for name, data in [("ff.json", b'{"name": \xff\xfe}'), ("cut.json", b'{"name": "\xe2\x82'),
                       ("latin1.json", '{"name": "Caf\u00e9", "x": }'.encode("latin-1"))]:
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(ValueError, match=name + r": not valid JSON") as refused:
            semtwin.load_setup(str(path))
        if name == "ff.json":  # the quoted byte 0xFF arrives as U+FFFD
            assert "\ufffd" in str(refused.value)


# ---- joints: names and values -----------------------------------------------------------------------
KIN = semtwin.KinematicTree(SETUP)
JOINT_CASES = [
    ("unknown joint", {"stage.w": 1.0}, r"stage\.w"),
    ("NaN value", {"stage.x": math.nan}, r"stage\.x"),
    ("infinite value", {"stage.x": math.inf}, r"stage\.x"),
    ("below the limit", {"stage.z": 1.0}, r"joint 'stage\.z': 1 mm is outside its limits \[3, 28\] mm"),
    ("above the limit", {"stage.tilt": 90.0}, r"stage\.tilt"),
]


@pytest.mark.parametrize("what,values,message", JOINT_CASES, ids=[c[0] for c in JOINT_CASES])
def test_joint_values_everywhere(what, values, message):
    with pytest.raises(ValueError, match=message):
        KIN.check(values)
    with pytest.raises(ValueError, match=message):
        semtwin.IrRenderer(SETUP).render(values)
    world = semtwin.CollisionWorld(SETUP)
    before = world.configuration
    with pytest.raises(ValueError, match=message):
        world.set_configuration(values)
    assert world.configuration == before  # a refused move leaves the rig where it was
    with pytest.raises(ValueError, match=message):
        semtwin.LiveEngine(SETUP, values)


JOINT_TEXT_CASES = [
    ("no equals sign", "stage.x", r"'stage\.x' is not of the form name=value"),
    ("no name", "=3", r"'=3' is not of the form name=value"),
    ("not a number", "stage.x=twelve", r"'stage\.x=twelve': 'twelve' is not a number"),
    ("given twice", "stage.x=1,stage.x=2", r"joint 'stage\.x' is given twice"),
    ("empty value", "stage.x=", r"'stage\.x=': '' is not a number"),
]


@pytest.mark.parametrize("what,text,message", JOINT_TEXT_CASES, ids=[c[0] for c in JOINT_TEXT_CASES])
def test_joint_lists_as_typed(what, text, message):
    with pytest.raises(ValueError, match=message):
        joint_args.parse_joint_assignments(text)


def test_joint_lists_that_parse_are_then_checked_by_the_kinematics():
    # float() takes these; the kinematics refuses them with the joint's name.
    for text in ("stage.x=nan", "stage.x=inf", "stage.x=1e400", "stage.q=1"):
        values = joint_args.parse_joint_assignments(text)
        with pytest.raises(ValueError, match=r"stage\.[xq]"):
            KIN.check(values)
    assert joint_args.parse_joint_assignments(" , ,") == {}


# ---- images and frames ----------------------------------------------------------------------------
GOOD = np.full((64, 64), 128, np.uint8)
IMAGE_CASES = [
    ("empty", np.zeros((0, 0), np.uint8), r"empty|0x0"),
    ("one-dimensional", np.zeros(100, np.uint8), r"2-D|shape"),
    ("three channels", np.zeros((64, 64, 3), np.uint8), r"shape \(64, 64, 3\)"),
    ("wrong dtype int64", np.zeros((64, 64), np.int64), r"int64"),
    ("wrong dtype float64", np.zeros((64, 64), np.float64), r"float64"),
    ("NaN", np.where(np.eye(64, dtype=bool), np.nan, 0.5).astype(np.float32), r"not finite"),
    ("infinity", np.full((64, 64), np.inf, np.float32), r"not finite"),
    ("not an array", "frame.png", r"array|image"),
]


@pytest.fixture(scope="module")
def engine():
    """One lossless engine for every frame case (each engine renders a reference: seconds)."""
    e = semtwin.LiveEngine(SETUP, {}, lossless=True)
    e.start()
    yield e
    e.stop()


@pytest.mark.parametrize("what,image,message", IMAGE_CASES, ids=[c[0] for c in IMAGE_CASES])
def test_images_for_surf_and_the_engine(what, image, message, engine):
    with pytest.raises((ValueError, TypeError), match=message):
        semtwin.surf(image)
    with pytest.raises((ValueError, TypeError), match=message):
        engine.push(image)
    assert engine.stats()["received"] == 0  # a refused frame is not counted, nor mapped
    assert engine.drain() == []


def test_frames_the_engine_takes_but_cannot_map_come_back_lost_with_why(engine):
    frames = {"black": np.zeros((576, 604), np.uint8), "tiny": np.zeros((8, 8), np.uint8),
              "wrong size": np.full((288, 302), 90, np.uint8)}
    for i, (name, frame) in enumerate(frames.items()):
        engine.push(frame, name=name, index=i)
    deadline = 0
    results = {}
    while len(results) < len(frames) and deadline < 300:
        for r in engine.drain():
            results[r["name"]] = r
        deadline += 1
        engine.wait(0.1)
    assert set(results) == set(frames)
    for name, r in results.items():
        assert r["status"] == "lost" and r["message"], (name, r["message"])
    assert engine.running  # and the engine goes on


# ---- geometry: degenerate points and cameras ---------------------------------------------------------
X = SQUARE
x = project(SQUARE)
GEOMETRY_CASES = [
    ("fewer than 4 points", lambda: semtwin.homography_dlt(x[:3], x[:3]), ValueError, r"4"),
    ("collinear points", lambda: semtwin.homography_dlt(np.c_[np.arange(6.0), np.arange(6.0)], x),
     ValueError, r"collinear|degenerate"),
    ("duplicated points", lambda: semtwin.homography_dlt(np.repeat(x[:1], 6, 0), x), ValueError,
     r"repeated|degenerate|collinear"),
    ("NaN points", lambda: semtwin.homography_dlt(np.where(np.eye(6, 2, dtype=bool), np.nan, x), x), ValueError,
     r"NaN|finite"),
    ("mismatched counts", lambda: semtwin.find_homography(x, x[:5]), ValueError, r"src|dst|same"),
    ("wrong shape", lambda: semtwin.find_homography(np.zeros((6, 3)), x), ValueError, r"src"),
    ("pose: fewer than 4 points", lambda: semtwin.estimate_pose(X[:3], x[:3], K), None, None),
    ("pose: singular K", lambda: semtwin.estimate_pose(X, x, np.zeros((3, 3))), ValueError, r"K"),
    ("pose: K not 3x3", lambda: semtwin.estimate_pose(X, x, np.eye(2)), ValueError, r"K"),
    ("pose: NaN in K", lambda: semtwin.estimate_pose(X, x, np.where(np.eye(3) > 0, np.nan, K)), ValueError, r"K"),
    ("pose: object and image counts differ", lambda: semtwin.estimate_pose(X, x[:5], K), ValueError,
     r"object and image points differ in number \(6 vs 5\)"),
    ("refine: NaN start", lambda: semtwin.refine_pose(X, x, K, np.eye(3), [0, 0, np.nan]), ValueError, r"t|finite"),
    ("posit: behind the camera", lambda: semtwin.posit(X + [0, 0, 1.0], project(X, t=(0, 0, -100.0)), K), None, None),
]


@pytest.mark.parametrize("what,call,error,message", GEOMETRY_CASES, ids=[c[0] for c in GEOMETRY_CASES])
def test_degenerate_geometry(what, call, error, message):
    if error is None:
        # Valid arguments with no answer: a status (estimate_pose) or semtwin.Error, never a pose.
        try:
            result = call()
        except (semtwin.Error, ValueError) as e:
            assert str(e)
            return
        status = getattr(result, "status", None)
        assert status is not None and status != "ok", (what, result)
        assert result.message, what
        return
    with pytest.raises(error, match=message):
        call()


# ---- the frame source, rates and outputs ---------------------------------------------------------------
def test_sources_rates_and_outputs(tmp_path):
    out = tmp_path / "track.csv"
    cases = [
        (dict(source=""), r"frame source: empty"),
        (dict(source=str(tmp_path / "none")), r"no such file, folder or device"),
        (dict(source=str(tmp_path)), r"the folder holds no images"),
        (dict(source=REPLAY, rate="-5"), r"rate '-5'|rate -5"),
        (dict(source=REPLAY, rate="quick"), r"rate 'quick'"),
        (dict(source=REPLAY, duration=0), r"duration 0"),
        (dict(source=REPLAY, start={"stage.x": 99.0}), r"stage\.x"),
    ]
    for kwargs, message in cases:
        args = dict(setup_path=REFERENCE, out_csv=str(out), progress=False, say=lambda *a: None)
        args.update(kwargs)
        with pytest.raises(ValueError, match=message):
            live.follow(**args)
        assert not out.exists(), kwargs  # a refused run writes nothing


def test_unwritable_outputs_are_refused_before_any_frame(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(stat.S_IRUSR | stat.S_IXUSR)
    in_the_way = tmp_path / "a_file"
    in_the_way.write_text("")
    targets = [tmp_path, in_the_way / "track.csv"]
    if os.geteuid() != 0:  # root writes anywhere: the locked folder only stops others
        targets.append(locked / "track.csv")
    for target in targets:
        with pytest.raises((ValueError, OSError), match=re.escape(str(target)) + "|" + re.escape(target.name)):
            live.follow(REFERENCE, REPLAY, str(target), progress=False, say=lambda *a: None)


def test_live_engine_options_out_of_range():
    for kwargs, message in [(dict(covariance_scale=0), r"covariance_scale = 0\.0+: must be positive"),
                            (dict(replay_rate_hz=math.nan), r"replay_rate_hz = nan: must be a finite number"),
                            (dict(reference_drift_mm=-1), r"reference_drift_mm = -1\.0+: must be positive"),
                            (dict(acceleration_density={"stage.x": 1.0}), r"acceleration_density has no value")]:
        with pytest.raises(ValueError, match=message):
            semtwin.LiveEngine(SETUP, {}, **kwargs)


def test_a_negative_replay_rate_means_the_recordings_own_rate():
    # Regression: the engine refused every rate below 0, so `follow --rate source` could never run.
    # The options are checked before the start (whose refusal costs no reference render).
    with pytest.raises(ValueError, match=r"stage\.x"):
        semtwin.LiveEngine(SETUP, {"stage.x": 99.0}, replay_rate_hz=live.replay_rate("source", SETUP))


def test_broken_links_in_a_frame_folder_are_frames_that_say_why(tmp_path):
    # Regression (found by the soak): entries that were not regular files were skipped silently,
    # so a folder of 10 000 frames gave 9 000 rows and no word about the rest.
    os.symlink(os.path.join(REPLAY, "frame_0000.png"), tmp_path / "a.png")
    os.symlink(tmp_path / "gone.png", tmp_path / "b.png")
    (tmp_path / "c.png").mkdir()  # a folder named like an image is no frame
    assert semtwin._native.frame_source_info(str(tmp_path))["count"] == 2
    results, stats = live.follow(REFERENCE, str(tmp_path), str(tmp_path / "track.csv"), rate="fast", lossless=True,
                                 progress=False, say=lambda *a: None)
    assert [r["name"] for r in results] == ["a.png", "b.png"]
    assert results[1]["status"] == "lost" and "b.png" in results[1]["message"], results[1]["message"]
