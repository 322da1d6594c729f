"""What each part of the IR camera model does to the marker's pose, step by step: the twin's
reference render at home (Cycles) is passed through one part of the camera model at a time and
mapped against itself, with the photometric step off (features + corners), on with an isotropic
blur model, and on with the blur's anisotropy (the default). Same view, same radiance: any pose
error is the camera model's doing. Prints the camera-frame depth error (um) and the rotation
error (deg).

    blender --background --factory-startup -noaudio --python-exit-code 1 \\
        --python scripts/bench_camera_model_bias.py [-- --samples 64 --seeds 4]
"""
import argparse
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

import semtwin  # noqa: E402
from semtwin import frame_mapping  # noqa: E402
from semtwin._native import SMALL_MARKER_HESSIAN_THRESHOLD  # noqa: E402
from semtwin.blender import render, rig as rig_module  # noqa: E402
from semtwin.conventions import grey_from_colour  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
NONE = dict(blur_sigma_px=0.0, vignetting=0.0, gain=1.0, black_level=0.0, shot_noise=0.0, read_noise=0.0,
            line_jitter_px=0.0, gamma=0.45)  # the set-up's calibrated response
PARTS = {
    "none (response only)": {},
    "blur 0.7 px": dict(blur_sigma_px=0.7),
    "blur 1.2 px": dict(blur_sigma_px=1.2),
    # (sigma along the lines, across them): what line jitter and the video bandwidth do
    "blur 0.78 x 0.7 px": dict(blur_xy=(0.78, 0.7)),
    "blur 1.0 x 0.7 px": dict(blur_xy=(1.0, 0.7)),
    "vignetting 25 %": dict(vignetting=0.25),
    "black level 0.02": dict(black_level=0.02),
    "line jitter 0.15 px": dict(line_jitter_px=0.15),
    "shot + read noise": dict(shot_noise=0.004, read_noise=0.008),
    "gamma 1/2.2 (calibrated 0.45)": dict(gamma=1 / 2.2),
    "all (the demo's camera)": dict(blur_sigma_px=0.7, vignetting=0.25, black_level=0.02, shot_noise=0.004,
                                    read_noise=0.008, line_jitter_px=0.15, gamma=1 / 2.2),
}


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--samples", type=int, default=64)
    p.add_argument("--seeds", type=int, default=4, help="noise seeds per random part")
    args = p.parse_args(argv)

    rig = rig_module.build_rig(SETUP)
    setup, kin = rig_module.setup_of(rig)
    home = kin.home()
    work = tempfile.mkdtemp(prefix="semtwin_bias_")
    out = render.render_ir(os.path.join(work, "reference.exr"), passes=("index",), samples=args.samples)
    import json

    with open(out["sidecar"], encoding="utf-8") as f:
        sidecar = json.load(f)
    mask = frame_mapping.marker_mask_from_index_pass(out["passes"]["index"], sidecar)
    linear = cv2.imread(out["image"], cv2.IMREAD_UNCHANGED)
    linear = grey_from_colour(linear, "BGR")  # the grey the twin's PNG holds
    srgb = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.clip(linear, 0, 1) ** (1 / 2.4) - 0.055)
    reference_png = np.rint(np.clip(srgb, 0, 1) * 255).astype(np.uint8)  # as the twin's PNG holds it
    reference = semtwin.build_reference_map(setup, reference_png, mask, home, SMALL_MARKER_HESSIAN_THRESHOLD)
    truth = np.linalg.inv(kin.chamber_from_camera(home)) @ kin.chamber_from_frame("marker", home)

    print(f"reference: {args.samples} samples, {reference.size} features, {reference.surface_pixels} textured px")
    print(f"{'camera model part':32s} {'corners: z um':>14s} {'deg':>6s} {'isotropic: z um':>16s} {'deg':>6s}"
          f" {'anisotropic: z um':>18s} {'deg':>6s}")
    steps = ((False, False), (True, False), (True, True))  # (photometric, anisotropic blur)
    for name, part in PARTS.items():
        params = dict(NONE, **part)
        blur_xy = params.pop("blur_xy", None)
        source = linear if blur_xy is None else cv2.GaussianBlur(linear, (0, 0), blur_xy[0], sigmaY=blur_xy[1])
        random = params["shot_noise"] > 0 or params["line_jitter_px"] > 0
        cells = []
        for photometric, anisotropic in steps:
            z, deg = [], []
            for seed in range(args.seeds if random else 1):
                frame = semtwin.simulate_ir_capture(source, seed=7 + seed, **params)
                r = semtwin.FrameMapper(setup, reference, home, hessian_threshold=SMALL_MARKER_HESSIAN_THRESHOLD,
                                        photometric=photometric, anisotropic_blur=anisotropic).process(frame)
                if r["status"] == "lost":
                    continue
                P = r["camera_from_marker"]
                z.append((P[2, 3] - truth[2, 3]) * 1000)
                c = np.clip((np.trace(P[:3, :3] @ truth[:3, :3].T) - 1) / 2, -1, 1)
                deg.append(np.degrees(np.arccos(c)))
            spread = f"±{np.std(z):.0f}" if len(z) > 1 else ""
            cells.append(f"{np.mean(z):8.1f}{spread:>6s} {np.mean(deg):6.3f}")
        print(f"{name:32s} {cells[0]:>21s} {cells[1]:>23s} {cells[2]:>25s}")


main()
