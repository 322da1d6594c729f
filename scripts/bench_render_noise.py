"""How far the Monte Carlo noise a Cycles render keeps moves the marker's measured depth, at the
demo's render settings. At home and at stage.z +0.5 mm: the simulated scene (the demo's
`clean_radiance`) rendered with N seeds, each mapped once against one twin render at the truth;
and N twin renders at the truth, each against the mean of the scene's N renders. Frames through
the full IR camera model, averaged linearly. Prints the camera-frame depth error (um) of each,
their spread, for the photometric step weighted by brightness bands and unweighted.

    blender --background --factory-startup -noaudio --python-exit-code 1 \\
        --python scripts/bench_render_noise.py [-- --seeds 4 --frames 512 --samples 4096 --out DIR]

About 40 s a render on two idle cores (4 seeds: 16 renders, 12 minutes).
"""
import argparse
import json
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")

import bpy  # noqa: E402
import cv2  # noqa: E402
import numpy as np  # noqa: E402

import semtwin  # noqa: E402
from semtwin import frame_mapping, paper_experiment  # noqa: E402
from semtwin.blender import render, rig as rig_module  # noqa: E402
from semtwin._native import SMALL_MARKER_HESSIAN_THRESHOLD as HESSIAN_THRESHOLD  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
POSITIONS = {"home": {}, "stage.z +0.5 mm": {"stage.z": 15.5}}


def twin_view(rig, setup, kin, path, seed, samples):
    """A twin render as the demo's TwinCamera makes one (one repeat), with its own seed."""
    box = frame_mapping.marker_pixel_box(setup, rig_module.joint_values(rig))
    out = render.render_ir(path, passes=("index",), samples=samples, region=box, bit_depth=16,
                           noise_threshold=paper_experiment.NOISE_THRESHOLD, per_light=True, seed=seed)
    with open(out["sidecar"], encoding="utf-8") as f:
        sidecar = json.load(f)
    return cv2.imread(out["image"], cv2.IMREAD_UNCHANGED), frame_mapping.marker_mask_from_index_pass(out["passes"]["index"], sidecar)


def averaged_frame(setup, radiance, seed, frames):
    average = semtwin.StaticFrameAverage(max_frames=frames, setup=setup)
    for k in range(frames):
        frame = average.push(semtwin.simulate_ir_capture(radiance, seed=seed * 1000 + k))
    return frame


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_render_noise.py")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--frames", type=int, default=512, help="camera frames averaged per measurement")
    parser.add_argument("--samples", type=int, default=paper_experiment.TWIN_SAMPLES,
                        help="each pixel's maximum, adaptive at the demo's noise threshold (the demo's: 4096)")
    parser.add_argument("--out", default=None, help="keep the renders here (default: a temporary folder)")
    args = parser.parse_args(argv)
    paper_experiment.MARKER_SAMPLES = args.samples  # the simulated scene's marker box
    out = args.out or tempfile.mkdtemp(prefix="semtwin_render_noise_")
    os.makedirs(out, exist_ok=True)
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    rig = rig_module.build_rig(SETUP)
    setup, kin = rig_module.setup_of(rig)
    for label, change in POSITIONS.items():
        joints = kin.validate(change)
        rig_module.set_joints(rig, joints, limit_motion=False)
        truth = np.linalg.inv(kin.chamber_from_camera(joints)) @ kin.chamber_from_frame("marker", joints)
        stem = label.split()[0].replace(".", "_")
        scenes = [paper_experiment.clean_radiance(rig, os.path.join(out, f"{stem}_scene_{s}.exr"), 32, 100 + s)
                  for s in range(args.seeds)]
        views = [twin_view(rig, setup, kin, os.path.join(out, f"{stem}_twin_{s}.png"), s, args.samples) for s in range(args.seeds)]
        scene_frames = [averaged_frame(setup, radiance, 100 + s, args.frames) for s, radiance in enumerate(scenes)]
        mean_frame = averaged_frame(setup, np.mean(scenes, axis=0).astype(np.float32), 99, args.frames)

        def depth_um(frame, view, bands):
            image, mask = view
            reference = semtwin.build_reference_map(setup, image, mask, joints, HESSIAN_THRESHOLD)
            result = semtwin.FrameMapper(setup, reference, joints, hessian_threshold=HESSIAN_THRESHOLD,
                                    noise_bands=bands).process(frame)
            if result["status"] == "lost":
                return float("nan")
            return (result["camera_from_marker"][2, 3] - truth[2, 3]) * 1000

        for bands in (6, 1):
            by_scene = [depth_um(f, views[0], bands) for f in scene_frames]
            by_twin = [depth_um(mean_frame, v, bands) for v in views]
            print(f"{label:16s} noise bands {bands}: scene seeds {np.round(by_scene, 1)} um (sd "
                  f"{np.std(by_scene, ddof=1):.1f}), twin seeds {np.round(by_twin, 1)} um (sd "
                  f"{np.std(by_twin, ddof=1):.1f})", flush=True)
    print(f"renders in {out}")


if __name__ == "__main__":
    main()
