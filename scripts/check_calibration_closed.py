#!/usr/bin/python3
"""The closed check of calibration on the twin (docs/calibration.md): a chessboard plate on the
stage, rendered by the native IR renderer (which traces the lens's distortion) with a camera whose
intrinsics, distortion and pose are known and differ from the reference set-up's; then calibrated
from those renders alone, as an operator would from real frames: intrinsics from the board images,
the camera's pose from the same images and the stage joints (hand-eye); the recovered values
against the ones rendered with.

    /usr/bin/python3 scripts/check_calibration_closed.py [--out-dir out/calibration_closed] [--views N]

Takes a few minutes on 2 cores (the renders). Prints the table docs/calibration.md quotes.
"""
import argparse
import csv
import json
import os
import sys
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import semtwin  # noqa: E402
from semtwin import calibration  # noqa: E402

BOARD = (9, 6)        # inner corners
SQUARE_MM = 2.5       # a 25 x 17.5 mm plate: much of the view at 101 mm, clear of the pole piece
TRUE_DISTORTION = [-0.12, 0.06, 5e-4, -3e-4, 0.0]
TRUE_PRINCIPAL_POINT = [305.25, 283.75]
TRUE_PITCH = [0.0083, 0.00835]
# The camera's true mount: the reference look-at moved by a few mm and degrees.
TRUE_EYE, TRUE_TARGET = [-63.2, -61.5, 36.1], [0.8, -0.6, -14.2]


def board_setup_doc():
    with open(os.path.join(ROOT, "scenes", "hitachi_s4500.json"), encoding="utf-8") as f:
        doc = json.load(f)
    camera = doc["camera"]
    camera.update(distortion=TRUE_DISTORTION, principal_point_px=TRUE_PRINCIPAL_POINT, pixel_pitch_mm=TRUE_PITCH)
    mount = next(j for j in doc["joints"] if j["name"] == "chamber.camera_mount")
    mount["origin"] = {"eye": TRUE_EYE, "target": TRUE_TARGET, "up": [0, 0, 1]}
    doc["materials"]["board_white"] = {"color": [0.9, 0.9, 0.9], "roughness": 0.9}
    doc["materials"]["board_black"] = {"color": [0.02, 0.02, 0.02], "roughness": 0.9}
    cols, rows = BOARD[0] + 1, BOARD[1] + 1
    shapes = [{"type": "box", "size": [cols * SQUARE_MM + 4, rows * SQUARE_MM + 4, 0.3],
               "origin": {"xyz": [0, 0, -0.15]}, "material": "board_white"}]
    for r in range(rows):
        for c in range(cols):
            if (r + c) % 2 == 0:
                x = (c - (cols - 1) / 2) * SQUARE_MM
                y = (r - (rows - 1) / 2) * SQUARE_MM
                shapes.append({"type": "box", "size": [SQUARE_MM, SQUARE_MM, 0.02],
                               "origin": {"xyz": [x, y, 0.01]}, "material": "board_black"})
    # The manipulators are taken out, as an operator would swing them away: the plate fills the view.
    arms = {b["name"] for b in doc["bodies"] if b["name"].startswith(("left_", "right_"))}
    doc["bodies"] = [b for b in doc["bodies"] if b["name"] not in arms]
    doc["joints"] = [j for j in doc["joints"] if j["child"] not in arms]
    doc["frames"] = [f for f in doc.get("frames", []) if f["body"] not in arms]
    for key in ("allow", "warnings"):
        doc["collision"][key] = [e for e in doc["collision"].get(key, []) if not set(e["bodies"]) & arms]
    doc["bodies"].append({"name": "calibration_board", "role": "frame", "shapes": shapes})
    # On the marker body, 1.5 mm above the plate (over the cubes), as a plate laid on the holder.
    doc["joints"].append({"name": "board.mount", "type": "fixed", "parent": "marker", "child": "calibration_board",
                          "origin": {"xyz": [0, 0, 1.5]}})
    doc.setdefault("collision", {}).setdefault("allow", []).append(
        {"bodies": ["calibration_board", "marker"], "reason": "the plate lies on the marker for calibration"})
    return doc


def configurations(count):
    """Stage configurations that turn the board about two axes (tilt, rz) and move it in x, y, z."""
    rng = np.random.default_rng(11)
    out = []
    for k in range(count):
        out.append({"stage.tilt": float(rng.uniform(-5, 30)), "stage.rz": float(rng.uniform(-35, 35) % 360),
                    "stage.x": float(12.5 + rng.uniform(-2, 2)), "stage.y": float(12.5 + rng.uniform(-2, 2)),
                    "stage.z": float(rng.uniform(17, 21))})
    return out


def rotation_angle_deg(R):
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out-dir", default=os.path.join(ROOT, "out", "calibration_closed"))
    p.add_argument("--views", type=int, default=16)
    p.add_argument("--reuse-renders", action="store_true", help="calibrate from the renders of an earlier run")
    args = p.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    setup_path = os.path.join(args.out_dir, "board_setup.json")
    with open(setup_path, "w", encoding="utf-8") as f:
        json.dump(board_setup_doc(), f, indent=1)
    setup = semtwin.load_setup(setup_path)
    kin = semtwin.KinematicTree(setup)
    renderer = semtwin.IrRenderer(setup, pixel_samples=3, light_samples=2, bounce_samples=0,
                                  threads=os.cpu_count() or 1)
    full_frame = (0, 0, setup.camera.width, setup.camera.height)
    K_true, d_true = np.asarray(setup.camera.K), np.asarray(setup.camera.distortion)
    chamber_from_camera_true = np.asarray(kin.chamber_from_camera(kin.home()))

    started = time.perf_counter()
    images, rows = [], []
    for i, q in enumerate(configurations(args.views)):
        q = kin.validate(q)
        path = os.path.join(args.out_dir, f"board_{i:02d}.png")
        if not (args.reuse_renders and os.path.exists(path)):  # the configurations are seeded: the same
            image = renderer.render(q, full_frame)[0]
            cv2.imwrite(path, np.clip(np.rint(image * 255), 0, 255).astype(np.uint8))
        images.append(path)
        rows.append(q)
    render_s = time.perf_counter() - started
    joints_csv = os.path.join(args.out_dir, "joints.csv")
    names = sorted(rows[0])
    with open(joints_csv, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["image", *names])
        for path, q in zip(images, rows):
            w.writerow([os.path.basename(path), *(f"{q[n]:.6f}" for n in names)])

    started = time.perf_counter()
    intr = calibration.intrinsics(images, BOARD, SQUARE_MM)
    K = np.asarray(intr["K"])
    rows_used = [q for path, q in zip(images, rows) if path in intr["views_used"]]
    poses = calibration.stage_poses(setup, rows_used, "calibration_board")
    # The intrinsics-only calibration estimates a pose per view; the stage's motions are known, so
    # the hand-eye solve refines the intrinsics with the camera's pose over all views at once.
    extr = calibration.extrinsics(intr["views_used"], poses, K, intr["distortion"], BOARD, SQUARE_MM,
                                  mounting="camera_fixed", base="chamber", hand="board", refine_intrinsics=True)
    K_board_only = K
    K = np.asarray(extr["K"])
    calib_s = time.perf_counter() - started
    T = np.asarray(extr["chamber_from_camera"])
    dt = T[:3, 3] - chamber_from_camera_true[:3, 3]
    dr = rotation_angle_deg(T[:3, :3].T @ chamber_from_camera_true[:3, :3])
    board_pose = np.asarray(extr["board_from_board"]) if "board_from_board" in extr else None

    print(f"{len(images)} renders ({render_s:.1f} s), board found in {len(intr['views_used'])}; "
          f"calibration {calib_s:.1f} s")
    print(f"{'parameter':10s} {'true':>12s} {'board only':>12s} {'error':>9s} {'with stage':>12s} {'1 sigma':>10s} "
          f"{'error':>9s}")
    for i, (name, r, c) in enumerate((("fx", 0, 0), ("fy", 1, 1), ("cx", 0, 2), ("cy", 1, 2))):
        true, alone, got = K_true[r, c], K_board_only[r, c], K[r, c]
        print(f"{name:10s} {true:12.3f} {alone:12.3f} {100 * (alone - true) / true:8.3f}% {got:12.3f} "
              f"{extr['sigma'][name]:10.3f} {100 * (got - true) / true:8.3f}%")
    for k, name in enumerate(("k1", "k2", "p1", "p2", "k3")):
        print(f"{name:10s} {d_true[k]:12.5f} {intr['distortion'][k]:12.5f} {'':9s} {extr['distortion'][k]:12.5f} "
              f"{extr['sigma'][name]:10.5f} {extr['distortion'][k] - d_true[k]:+9.5f}")
    print(f"intrinsics-only RMS reprojection {intr['rms_px']:.4f} px")
    print(f"camera position error ({dt[0]:+.4f}, {dt[1]:+.4f}, {dt[2]:+.4f}) mm, |{np.linalg.norm(dt):.4f}| mm, "
          f"1 sigma ({', '.join(f'{v:.4f}' for v in extr['sigma_camera']['translation_mm'])}) mm")
    print(f"camera rotation error {dr:.4f} deg, 1 sigma ({', '.join(f'{v:.4f}' for v in extr['sigma_camera']['rotation_deg'])}) deg")
    print(f"hand-eye RMS reprojection {extr['rms_px']:.4f} px")
    worst_K = max(abs(K[0, 0] / K_true[0, 0] - 1), abs(K[1, 1] / K_true[1, 1] - 1), abs(K[0, 2] / K_true[0, 2] - 1),
                  abs(K[1, 2] / K_true[1, 2] - 1))
    verdict = {"intrinsics_within_0.2%": bool(worst_K < 0.002), "position_within_0.1mm": bool(np.linalg.norm(dt) < 0.1),
               "rotation_within_0.05deg": bool(dr < 0.05)}
    print("checks: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in verdict.items()))
    with open(os.path.join(args.out_dir, "closed_check.json"), "w", encoding="utf-8") as f:
        json.dump({"intrinsics": intr, "extrinsics": extr, "true_K": K_true.tolist(), "true_distortion": d_true.tolist(),
                   "true_chamber_from_camera": chamber_from_camera_true.tolist(),
                   "position_error_mm": dt.tolist(), "rotation_error_deg": dr, "render_s": render_s, "checks": verdict,
                   "board_pose": board_pose.tolist() if board_pose is not None else None}, f, indent=1)
    return 0 if all(verdict.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
