#!/usr/bin/python3
"""How one camera parameter at a time moves the marker's mapped pose at home: single frames of the
native painter (other settings than the references) through the analogue camera model, each with
its own noise, mapped by a fresh mapper against one native reference. Prints, per camera, the
mean and scatter of the camera-frame error along the line of sight (z) and across it (x, y).

    /usr/bin/python3 scripts/bench_camera_response.py [--frames 24] [--camera '{"gamma": 0.5}' ...]

Without --camera: the set-up's camera and gammas 0.38, 0.5 and 0.6 (the set-up says 0.45). Each
camera twice: with the response exponent fitted (photometric_alignment.hpp) and with the set-up's curve.
About 10 s a camera on 2 cores."""

import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import numpy as np  # noqa: E402

from semtwin import _native, conventions, trajectories  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")



def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--camera", action="append", type=json.loads,
                   help="camera-model parameters over the set-up's (JSON), e.g. '{\"gamma\": 0.5}'")
    args = p.parse_args()
    cameras = args.camera or [{}, {"gamma": 0.38}, {"gamma": 0.5}, {"gamma": 0.6}]
    if args.frames < 2:
        raise SystemExit("--frames must be at least 2")
    setup = _native.load_setup(SETUP)
    kin = _native.KinematicTree(setup)
    home = kin.home()
    truth = np.linalg.inv(kin.chamber_from_camera(home)) @ kin.chamber_from_frame("marker", home)
    reference = _native.IrRenderer(setup)
    image, mask, _ = reference.render(home, region=trajectories._grown_box(reference, home, 90, setup))
    reference_map = _native.build_reference_map(setup, image, mask, home)
    painter = _native.IrRenderer(setup, **trajectories.PAINTER)
    scene = conventions.linear_from_srgb(painter.render(home, region=trajectories._grown_box(painter, home, 90, setup))[0])
    for change in cameras:
        camera = dict(trajectories.CAMERA, **change)
        for fitted in (True, False):
            errors, exponents, statuses = [], [], []
            for i in range(args.frames):
                mapper = _native.FrameMapper(setup, reference_map, home, frame_to_frame=False, response_exponent=fitted)
                r = mapper.process(_native.simulate_ir_capture(scene, seed=i + 1, **camera))
                statuses.append(r["status"])
                if r["status"] == "lost":
                    continue
                errors.append(1000 * (np.array(r["camera_from_marker"])[:3, 3] - truth[:3, 3]))
                exponents.append(r["frame_response_exponent"])
            e = np.array(errors)
            print(f"{json.dumps(change):28s} {'exponent fitted' if fitted else 'set-up curve   '}: z {e[:, 2].mean():+7.1f} um (scatter {e[:, 2].std():5.1f}), "
                  f"x {e[:, 0].mean():+5.1f}, y {e[:, 1].mean():+5.1f} um; exponent {np.mean(exponents):.3f}; "
                  f"{statuses.count('tracked')} tracked, {statuses.count('low_confidence')} low-confidence, "
                  f"{statuses.count('lost')} lost of {args.frames}", flush=True)


if __name__ == "__main__":
    main()
