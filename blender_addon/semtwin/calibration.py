"""Calibration glue: the operator's images into the C++ calibration (semtwin._native), its results
into a calibration record (camera.json) and into the set-up description.

Three measurements, each a record with its date, sources and residuals:
- intrinsics: K, distortion (OpenCV's k1 k2 p1 p2 k3), their 1 sigma and the RMS reprojection
  error, from chessboard images;
- extrinsics: the camera's pose in the chamber from a chessboard on the stage seen at known stage
  configurations (or any carrier's known poses), a hand-eye solve;
- response: the camera's tone response (gamma) from frames of a still scene at known exposures.

apply_to_setup writes a record into a set-up file (a new one, or the same one replaced), checked by
reading it back with the core's parser first: on any failure the file is left as it was.
"""
import datetime
import glob
import json
import math
import os
import re

import numpy as np

from . import _native, safe_writes

KINDS = ("intrinsics", "extrinsics", "response")


def now_utc():
    return datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()


def expand_images(pattern, what="--images"):
    """The files a glob (or a comma-separated list of globs) names, sorted; ValueError if none."""
    paths = []
    for part in [p.strip() for p in str(pattern).split(",") if p.strip()]:
        matched = sorted(glob.glob(os.path.expanduser(part)))
        if not matched and os.path.isfile(part):
            matched = [part]
        paths += matched
    if not paths:
        raise ValueError(f"{what} {pattern!r}: no file matches")
    return [os.path.abspath(p) for p in paths]


def parse_board(text):
    """'9x6' -> (9, 6): the chessboard's inner corners, columns x rows."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", str(text))
    if not m:
        raise ValueError(f"--board {text!r}: expected inner corners as COLUMNSxROWS, e.g. 9x6")
    return int(m.group(1)), int(m.group(2))


def _sigma_named(names, values):
    return {n: float(v) for n, v in zip(names, values)}


def intrinsics(images, board=(9, 6), square_mm=25.0, fix_aspect_ratio=False, min_views=4, corner_window=0):
    """The intrinsics record from chessboard images (paths or grey arrays). corner_window: the
    corner refinement's half-size in px, 0 to choose it per view (docs/calibration.md)."""
    r = _native.calibrate_intrinsics(list(images), board=tuple(board), square_mm=float(square_mm),
                                     fix_aspect_ratio=fix_aspect_ratio, min_views=min_views,
                                     corner_window=int(corner_window))
    return {
        "kind": "intrinsics",
        "date": now_utc(),
        "board": {"inner_corners": list(board), "square_mm": float(square_mm)},
        "image_size": list(r["image_size"]),
        "K": np.asarray(r["K"]).tolist(),
        "distortion": np.asarray(r["distortion"]).tolist(),
        "rms_px": float(r["rms_px"]),
        "views_used": list(r["views_used"]),
        "views_without_board": list(r["views_without_board"]),
        "view_rms_px": [float(v) for v in r["view_rms_px"]],
        "view_spread_deg": float(r["view_spread_deg"]),
        "sigma": {**_sigma_named(("fx", "fy", "cx", "cy"), r["sigma_K"]),
                  **_sigma_named(("k1", "k2", "p1", "p2", "k3"), r["sigma_distortion"])},
        "fix_aspect_ratio": bool(fix_aspect_ratio),
        "corner_window_px": int(corner_window) or "adaptive",
        "detections": [{"source": d["source"], "found": bool(d["found"]),
                        "corners_px": np.asarray(d["corners"]).round(4).tolist()} for d in r["detections"]],
    }


def read_visp_pose(path):
    """A ViSP vpPoseVector file (YAML: tx ty tz in m, theta-u in rad) as a 4x4 pose in mm."""
    with open(path, encoding="utf-8") as f:
        values = [float(v) for v in re.findall(r"\[\s*([-+0-9.eE]+)\s*\]", f.read())]
    if len(values) != 6:
        raise ValueError(f"{path}: expected a ViSP pose vector (6 values: t in m, theta-u in rad), found {len(values)}")
    pose = np.eye(4)
    pose[:3, 3] = np.array(values[:3]) * 1000.0
    pose[:3, :3] = rotation_from_vector(values[3:])
    return pose


def rotation_from_vector(v):
    v = np.asarray(v, float)
    angle = np.linalg.norm(v)
    if angle < 1e-300:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def read_intrinsics(path):
    """K and distortion from a calibration record (camera.json) or a ViSP camera XML."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if path.endswith(".xml"):
        def tag(name):
            m = re.search(rf"<{name}>\s*([-+0-9.eE]+)\s*</{name}>", text)
            if not m:
                raise ValueError(f"{path}: no <{name}> in this ViSP camera file")
            return float(m.group(1))
        return np.array([[tag("px"), 0, tag("u0")], [0, tag("py"), tag("v0")], [0, 0, 1]]), [0.0] * 5
    doc = json.loads(text)
    if "K" not in doc or "distortion" not in doc:
        raise ValueError(f"{path}: expected a calibration record with K and distortion (semtwin calibrate intrinsics)")
    return np.asarray(doc["K"], float), list(doc["distortion"])


def read_joint_table(path):
    """A CSV with a header of joint names (an optional first column `image`), one row per image."""
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise ValueError(f"{path}: expected a header of joint names and one row per image")
    header = [h.strip() for h in rows[0]]
    out = []
    for n, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}: line {n} has {len(row)} values for {len(header)} columns")
        values = {}
        for name, cell in zip(header, row):
            if name == "image":
                continue
            try:
                values[name] = float(cell)
            except ValueError:
                raise ValueError(f"{path}: line {n}, {name}: {cell!r} is not a number") from None
        out.append(values)
    return out


def _pose_sigma(s):
    return {"translation_mm": np.asarray(s["translation_mm"]).tolist(), "rotation_deg": np.asarray(s["rotation_deg"]).tolist()}


def extrinsics(images, base_from_hand, K, distortion, board=(9, 6), square_mm=25.0, mounting="camera_fixed",
               base="chamber", hand="stage", corner_window=0, refine_intrinsics=False):
    """The extrinsics record: the camera's pose in the base (camera_fixed: base_from_camera, e.g.
    chamber_from_camera) or on the hand (camera_on_hand), from the board seen with the carrier at
    the given poses (4x4, mm)."""
    r = _native.calibrate_hand_eye(list(images), [np.asarray(p, float) for p in base_from_hand], np.asarray(K, float),
                                   list(distortion), board=tuple(board), square_mm=float(square_mm), mounting=mounting,
                                   corner_window=int(corner_window), refine_intrinsics=bool(refine_intrinsics))
    mount, carrier = (base, hand) if mounting == "camera_fixed" else (hand, base)
    return {
        "kind": "extrinsics",
        "date": now_utc(),
        "mounting": mounting,
        "board": {"inner_corners": list(board), "square_mm": float(square_mm)},
        # The intrinsics used: as given, or refined with the poses (refine_intrinsics).
        "K": np.asarray(r["K"]).tolist(),
        "distortion": [float(v) for v in r["distortion"]],
        "refine_intrinsics": bool(refine_intrinsics),
        "image_size": list(next(d["image_size"] for d in r["detections"] if d["found"])),
        f"{mount}_from_camera": np.asarray(r["mount_from_camera"]).tolist(),
        f"{carrier}_from_board": np.asarray(r["carrier_from_target"]).tolist(),
        "sigma_camera": _pose_sigma(r["sigma_camera"]),
        "sigma_board": _pose_sigma(r["sigma_target"]),
        **({"sigma": {**_sigma_named(("fx", "fy", "cx", "cy"), r["sigma_K"]),
                      **_sigma_named(("k1", "k2", "p1", "p2", "k3"), r["sigma_distortion"])}}
           if refine_intrinsics else {}),
        "start": {"method": r["start_method"], f"{mount}_from_camera": np.asarray(r["start_mount_from_camera"]).tolist()},
        "rms_px": float(r["rms_px"]),
        "views_used": list(r["views_used"]),
        "views_without_board": list(r["views_without_board"]),
        "view_rms_px": [float(v) for v in r["view_rms_px"]],
        "view_translation_mm": [float(v) for v in r["view_translation_mm"]],
        "view_rotation_deg": [float(v) for v in r["view_rotation_deg"]],
    }


def stage_poses(setup, joint_rows, body):
    """chamber_from_body at each row's joint values (the others at home): the carrier's poses."""
    kin = _native.KinematicTree(setup)
    return [np.asarray(kin.chamber_from_body(body, row)) for row in joint_rows]


def response(frames, exposures):
    """The response record from 8-bit frames (paths or arrays) of a still scene at known exposures."""
    r = _native.fit_response(list(frames), [float(e) for e in exposures])
    return {"kind": "response", "date": now_utc(), "gamma": float(r["gamma"]), "sigma": {"gamma": float(r["sigma_gamma"])},
            "black_level": float(r["black_level"]), "rms_255": float(r["rms_255"]), "pixels_used": int(r["pixels_used"]),
            "exposures": [float(e) for e in exposures], "views_used": list(r["sources"])}


def write_json(path, doc):
    """Writes doc to path whole or not at all (a temporary file renamed over it)."""
    return safe_writes.replace_atomically(path, json.dumps(doc, indent=1) + "\n")


def rpy_deg_from_rotation(R):
    """Roll, pitch, yaw (degrees) with R = Rz(yaw) Ry(pitch) Rx(roll), the set-up file's convention."""
    R = np.asarray(R, float)
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return [math.degrees(roll), math.degrees(pitch), math.degrees(yaw)]


def _origin_of(pose):
    return {"xyz": [float(v) for v in np.asarray(pose)[:3, 3]], "rpy": rpy_deg_from_rotation(np.asarray(pose)[:3, :3])}


def _summary(record):
    """What the set-up keeps of a record: how it was made and how well it fits, not the detections."""
    keep = ("date", "views_used", "views_without_board", "rms_px", "rms_255", "sigma", "sigma_camera", "board",
            "mounting", "exposures", "view_rms_px", "view_translation_mm", "view_rotation_deg", "black_level")
    out = {k: record[k] for k in keep if k in record}
    out["sources"] = out.pop("views_used", [])
    return out


def _apply_intrinsics(doc, record, source):
    camera = doc["camera"]
    w, h = camera["resolution"]
    if list(record["image_size"]) != [w, h]:
        raise ValueError(f"{source}: calibrated at {record['image_size'][0]}x{record['image_size'][1]} px but the "
                         f"set-up's camera is {w}x{h}: calibrate from frames at the camera's resolution")
    K = np.asarray(record["K"], float)
    pitch = camera["pixel_pitch_mm"]
    pitch_x = float(pitch if isinstance(pitch, (int, float)) else pitch[0])
    # K = f / pitch: the pitch (the sensor's datasheet) is kept, f and the pitch's y follow from fx, fy.
    camera["focal_length_mm"] = K[0, 0] * pitch_x
    camera["pixel_pitch_mm"] = [pitch_x, K[0, 0] * pitch_x / K[1, 1]]
    camera["principal_point_px"] = [K[0, 2], K[1, 2]]
    camera["distortion"] = [float(v) for v in record["distortion"]]


def _apply_extrinsics(doc, record, setup, source):
    if record.get("mounting") != "camera_fixed" or "chamber_from_camera" not in record:
        raise ValueError("only a fixed camera's pose in the chamber (chamber_from_camera) can be written into a set-up")
    if record.get("refine_intrinsics"):  # the intrinsics were solved with the pose: both go in
        _apply_intrinsics(doc, record, source)
    chamber_from_camera = np.asarray(record["chamber_from_camera"], float)
    camera = doc["camera"]
    body = camera.get("body", "chamber")
    mount = next((j for j in doc["joints"] if j["child"] == body), None)
    if mount is not None and mount["type"] == "fixed" and mount["parent"] == "chamber":
        # The camera's body (its housing) moves with it: its mount's origin takes the pose.
        body_from_camera = np.asarray(setup.camera.body_from_camera, float)
        mount["origin"] = _origin_of(chamber_from_camera @ np.linalg.inv(body_from_camera))
    else:
        kin = _native.KinematicTree(setup)
        chamber_from_body = np.asarray(kin.chamber_from_body(body, kin.home()))
        camera["pose"] = _origin_of(np.linalg.inv(chamber_from_body) @ chamber_from_camera)


def apply_to_setup(setup_path, record, out_path=None):
    """Writes the record's measurement into a copy of the set-up (out_path, default: the set-up
    itself, replaced), with its summary under camera.calibration.<kind>. The new file is read back
    with the core's parser (and, for extrinsics, its camera pose compared) before it replaces
    anything: on failure nothing is written. Returns the path written."""
    kind = record.get("kind")
    if kind not in KINDS:
        raise ValueError(f"not a calibration record (kind {kind!r}, expected one of {', '.join(KINDS)})")
    setup_path = os.path.abspath(setup_path)
    out_path = os.path.abspath(out_path or setup_path)
    setup = _native.load_setup(setup_path)
    with open(setup_path, encoding="utf-8") as f:
        doc = json.load(f)
    if os.path.dirname(out_path) != os.path.dirname(setup_path) and "\"file\"" in json.dumps(doc):
        raise ValueError(f"{setup_path} names mesh files relative to its folder: write the calibrated set-up "
                         f"beside it, not in {os.path.dirname(out_path)}")
    if kind == "intrinsics":
        _apply_intrinsics(doc, record, setup_path)
    elif kind == "extrinsics":
        _apply_extrinsics(doc, record, setup, setup_path)
    else:
        doc["camera"]["response"] = {"gamma": float(record["gamma"])}
    doc["camera"].setdefault("calibration", {})[kind] = _summary(record)

    text = json.dumps(doc, indent=2) + "\n"
    checked = _native.parse_setup(text, os.path.dirname(out_path), out_path)
    if kind == "extrinsics":
        kin = _native.KinematicTree(checked)
        written = np.asarray(kin.chamber_from_camera(kin.home()))
        if not np.allclose(written, record["chamber_from_camera"], atol=1e-6):
            raise ValueError("the set-up written would not put the camera where the calibration found it")
    safe_writes.replace_atomically(out_path, text)
    return out_path
