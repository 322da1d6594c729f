#!/usr/bin/python3
"""The native renderer's bounce light sampled two ways (IrRenderOptions: a fixed stratified pattern,
share 0.5, the default; or the strata rotated per shading point, share 2.0), as the twin's
references at the truth: single frames mapped by a fresh mapper, the camera-frame depth error.

    /usr/bin/python3 scripts/bench_bounce_sampling.py [--cycles DIR ...] [--every 5] [--painter 10]

--cycles DIR: captured frames another renderer made, each with the .json sidecar `semtwin render`
and `semtwin sequence` write (its "joints" are the truth), e.g. `scripts/semtwin sequence --out-dir
DIR --count 100 --samples 16`; every --every-th frame is used. --painter N: the native painter
(trajectories.PAINTER) at home and N other configurations, no camera noise. docs/mapping.md has the
figures."""

import argparse
import glob
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from semtwin import _native, conventions, trajectories  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
VARIANTS = {"fixed, share 0.5": dict(bounce_rotation=False, bounce_gain=0.5),
            "rotated, share 2.0": dict(bounce_rotation=True, bounce_gain=2.0)}


def depth_error_um(setup, kin, renderer, frame, q):
    truth = np.linalg.inv(kin.chamber_from_camera(q)) @ kin.chamber_from_frame("marker", q)
    image, mask, _ = renderer.render(q)
    r = _native.FrameMapper(setup, _native.build_reference_map(setup, image, mask, q), q, frame_to_frame=False).process(frame)
    if r["status"] == "lost":
        return None
    return 1000 * (np.array(r["camera_from_marker"])[2, 3] - truth[2, 3])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cycles", action="append", default=[], help="a folder of captured frames with .json sidecars")
    p.add_argument("--every", type=int, default=5)
    p.add_argument("--painter", type=int, default=10, help="configurations besides home for the painter's part")
    args = p.parse_args()
    setup = _native.load_setup(SETUP)
    kin = _native.KinematicTree(setup)
    home = kin.home()
    renderers = {name: _native.IrRenderer(setup, threads=2, **o) for name, o in VARIANTS.items()}
    for folder in args.cycles:
        sidecars = sorted(glob.glob(os.path.join(folder, "*.json")))[::max(1, args.every)]
        errors = {name: [] for name in VARIANTS}
        for path in sidecars:
            with open(path, encoding="utf-8") as f:
                meta = json.load(f)
            frame = cv2.imread(os.path.splitext(path)[0] + ".png", cv2.IMREAD_UNCHANGED)
            if frame is None or "joints" not in meta:
                continue
            q = {k: v for k, v in meta["joints"].items() if k in home}
            for name, renderer in renderers.items():
                e = depth_error_um(setup, kin, renderer, frame, q)
                if e is not None:
                    errors[name].append(e)
        for name, e in errors.items():
            e = np.array(e)
            print(f"{folder}: {name:18s} {len(e):3d} frames, depth error mean {e.mean():+6.0f} um, "
                  f"median {np.median(e):+6.0f}, sd {e.std():5.0f}", flush=True)
    rng = np.random.default_rng(5)
    configs = [dict(home)]
    for _ in range(args.painter):
        q = dict(home)
        for j, d in (("stage.x", 0.5), ("stage.y", 0.5), ("stage.z", 0.5), ("stage.rz", 3.0)):
            q[j] += rng.uniform(-d, d)
        q["stage.tilt"] += rng.uniform(0, 3)
        configs.append(q)
    quiet = dict(trajectories.CAMERA, shot_noise=0, read_noise=0, line_jitter_px=0)
    for name, o in VARIANTS.items():
        painter = _native.IrRenderer(setup, **dict(trajectories.PAINTER, **o))
        z = []
        for q in configs:
            image = painter.render(q, region=trajectories._grown_box(painter, q, 90, setup))[0]
            linear = conventions.linear_from_srgb(image)
            z.append(depth_error_um(setup, kin, renderers[name], _native.simulate_ir_capture(linear, seed=1, **quiet), q))
        z = np.array([v for v in z if v is not None])
        print(f"painter: {name:18s} home {z[0]:+6.0f} um; {len(z) - 1} others, after taking home off: "
              f"rms {np.sqrt(((z[1:] - z[0]) ** 2).mean()):4.0f} um", flush=True)


if __name__ == "__main__":
    main()
