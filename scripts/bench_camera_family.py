#!/usr/bin/python3
"""Fidelity over a family of cameras the twin was not tuned on: analogue IR cameras whose
response, exposure, vignetting, blur, line jitter, interlacing, fixed-pattern and temporal noise
and compression are drawn from ranges a real one could have (semtwin/camera_family.py). For each camera:
single frames at home, mapped with the defaults and no registration (the bias the set-up does
not know, split along the line of sight and across it, and the reported 1 sigma against the
scatter); then the same camera registered on its home frames and a 0.5 mm move of each stage
axis mapped (the paper's experiment, single frames). Prints each camera and the median and worst.

    /usr/bin/python3 scripts/bench_camera_family.py [--cameras 12] [--frames 6] [--seed 0] [--out DIR]
                                                    [--scenes painter|cycles] [--cycles-samples 128]

The four scenes (home and the three moves, linear radiance) are rendered once, by the native
painter (other settings than the references; --scenes painter, the default) or by Cycles (another
renderer than the twin's references altogether; --scenes cycles, a few minutes in Blender the
first time, kept in OUT/cycles_scenes); each camera then makes its own frames from them. About
5 s a camera on 2 cores."""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")  # the Cycles scenes are float EXR
import cv2  # noqa: E402
import numpy as np  # noqa: E402

from semtwin import _native, conventions, live, trajectories  # noqa: E402
from semtwin.camera_family import CAMERA_RANGES, draw_camera  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
MOVES = {"stage.x": 0.5, "stage.y": 0.5, "stage.z": 0.5}


def cycles_scenes(positions, folder, samples):
    """{label: linear radiance} of Cycles renders at the positions (rendered once, then read back)."""
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "positions.json"), "w", encoding="utf-8") as f:
        json.dump(positions, f, indent=1)
    if not all(os.path.exists(os.path.join(folder, label + ".exr")) for label in positions):
        subprocess.run([os.environ.get("BLENDER", "blender"), "--background", "--factory-startup", "-noaudio",
                        "--python-exit-code", "1", "--python", os.path.join(ROOT, "scripts", "render_cycles_scenes.py"),
                        "--", SETUP, os.path.join(folder, "positions.json"), folder, str(samples)],
                       check=True, stdout=subprocess.DEVNULL)
    scenes = {}
    for label in positions:
        image = cv2.imread(os.path.join(folder, label + ".exr"), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise SystemExit(f"cannot read the Cycles scene {label}.exr in {folder}")
        scenes[label] = conventions.grey_from_colour(image, "BGR")
    return scenes


def marker_in_camera(kin, q):
    t = np.linalg.inv(kin.chamber_from_camera(q)) @ kin.chamber_from_frame("marker", q)
    return t[:3, 3]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cameras", type=int, default=12)
    p.add_argument("--frames", type=int, default=6, help="single frames per position and camera")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=os.path.join(ROOT, "out", "camera_family"))
    p.add_argument("--scenes", choices=("painter", "cycles"), default="painter",
                   help="who renders the scenes the cameras see: the native painter or Cycles")
    p.add_argument("--cycles-samples", type=int, default=128)
    p.add_argument("--response", choices=("fitted", "setup"), default="fitted",
                   help="the camera's response: fitted with the pose (the default) or the set-up's curve")
    args = p.parse_args()
    if args.cameras < 1 or args.frames < 2:
        raise SystemExit("--cameras must be at least 1 and --frames at least 2")
    setup = _native.load_setup(SETUP)
    kin = _native.KinematicTree(setup)
    home = kin.home()
    names = kin.joints_moving("marker")
    positions = {"home": {n: home[n] for n in names}}
    for j, d in MOVES.items():
        positions[j] = {n: kin.validate(dict(home, **{j: home[j] + d}))[n] for n in names}
    if args.scenes == "cycles":
        scenes = cycles_scenes(positions, os.path.join(args.out, f"cycles_scenes_{args.cycles_samples}"),
                               args.cycles_samples)
    else:
        painter = _native.IrRenderer(setup, **trajectories.PAINTER)
        scenes = {}
        for label, q in positions.items():
            image, _, box = painter.render(q, region=trajectories._grown_box(painter, q, 90, setup))
            scenes[label] = conventions.linear_from_srgb(image)
    rng = np.random.default_rng(args.seed)
    rows = []
    for c in range(args.cameras):
        camera = draw_camera(rng)
        folder = os.path.join(args.out, f"camera_{c:02d}")
        os.makedirs(folder, exist_ok=True)
        order = [(label, k) for label in positions for k in range(args.frames)]
        for i, (label, k) in enumerate(order):
            frame = _native.simulate_ir_capture(scenes[label], seed=1000 * c + i + 1, **camera)
            cv2.imwrite(os.path.join(folder, f"frame_{i:04d}.png"), frame)
        results, _ = live.follow(SETUP, folder, os.path.join(folder, "track.csv"), rate="fast", lossless=True,
                                 smooth=False, register_frames=args.frames, progress=False, say=lambda *a: None,
                                 response_exponent=args.response == "fitted")
        by_frame = {r["frame"]: r for r in results}
        # Home, before the registration takes effect (its last frame is put at home by it).
        true_home = marker_in_camera(kin, home)
        home_err, home_sigma = [], []
        for i in range(args.frames - 1):
            r = by_frame.get(i)
            if r is None or r["status"] == "lost":
                continue
            home_err.append(marker_in_camera(kin, dict(home, **r["raw_joints"])) - true_home)
            home_sigma.append(np.sqrt(np.array(r["covariance"])[5, 5]))
        home_err = np.array(home_err)
        row = {"camera": c, "model": camera, "home_frames": len(home_err)}
        if len(home_err):
            bias = home_err.mean(axis=0)
            row.update(home_line_of_sight_um=1000 * bias[2], home_across_um=1000 * float(np.hypot(bias[0], bias[1])),
                       home_scatter_z_um=1000 * float(home_err[:, 2].std()),
                       sigma_ratio_z=float(np.sqrt(np.mean(home_err[:, 2] ** 2)) / np.median(home_sigma)))
        # The moves, registered at home.
        for j_index, j in enumerate(MOVES, start=1):
            errs = []
            for k in range(args.frames):
                r = by_frame.get(j_index * args.frames + k)
                if r is None or r["status"] == "lost":
                    continue
                measured = kin.chamber_from_frame("marker", dict(home, **r["joints"]))[:3, 3]
                truth = kin.chamber_from_frame("marker", dict(home, **positions[j]))[:3, 3]
                errs.append(1000 * np.linalg.norm(measured - truth))
            row[f"move_{j}_um"] = float(np.median(errs)) if errs else float("nan")
        row["lost"] = sum(r["status"] == "lost" for r in results)
        row["low_confidence"] = sum(r["status"] == "low_confidence" for r in results)
        rows.append(row)
        print(f"camera {c:2d}: home {row.get('home_line_of_sight_um', float('nan')):+7.1f} um along the line of sight, "
              f"{row.get('home_across_um', float('nan')):5.1f} across, scatter {row.get('home_scatter_z_um', float('nan')):5.1f}, "
              f"rms/sigma {row.get('sigma_ratio_z', float('nan')):4.2f}; registered moves "
              + " ".join(f"{j[6:]} {row[f'move_{j}_um']:5.1f}" for j in MOVES)
              + f" um; {row['low_confidence']} low-confidence, {row['lost']} lost of {len(order)}"
              f"  (gamma {camera['gamma']:.2f}, blur {camera['blur_sigma_px']:.2f}+{camera['blur_along_lines_px']:.2f}, "
              f"vign {camera['vignetting']:.2f}, jpeg {camera['jpeg_quality']})", flush=True)
    keys = ["home_line_of_sight_um", "home_across_um", "home_scatter_z_um", "sigma_ratio_z"] + [f"move_{j}_um" for j in MOVES]
    summary = {}
    print(f"\nover {len(rows)} cameras ({args.frames} single frames a position):")
    for k in keys:
        v = np.array([r[k] for r in rows if k in r and np.isfinite(r[k])])
        if not len(v):
            continue
        worst = float(v[np.argmax(np.abs(v))]) if k != "sigma_ratio_z" else float(v.min())
        summary[k] = {"median": float(np.median(v)), "worst": worst}
        print(f"  {k:22s} median {np.median(v):+8.2f}   worst {worst:+8.2f}")
    with open(os.path.join(args.out, f"camera_family_{args.scenes}_{args.response}_seed{args.seed}.json"), "w", encoding="utf-8") as f:
        json.dump({"rows": rows, "summary": summary, "ranges": CAMERA_RANGES}, f, indent=1)


if __name__ == "__main__":
    main()
