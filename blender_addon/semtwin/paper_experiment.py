"""The paper's experiment at the precision protocol (`semtwin demo --precise`, about an hour on 2
cores): captured frames (IR camera model on) at home and after a move of each stage joint,
mapped against the twin's reference at home and then against renders at the estimate; the
measured move against the true one (docs/mapping.md). `semtwin demo` without --precise runs a
few-minute version (quick_demo.py) over the same moves."""

import os

import numpy as np

from . import _native, safe_writes

PAPER_MOVES = (  # the paper's experiment (a 0.5 mm stage move) and one move of each other stage joint
    ("stage.x +0.5 mm", {"stage.x": 13.0}),
    ("stage.y +0.5 mm", {"stage.y": 13.0}),
    ("stage.z +0.5 mm", {"stage.z": 15.5}),
    ("stage.rz +2 deg", {"stage.rz": 2.0}),
    ("stage.tilt +2 deg", {"stage.tilt": 2.0}),
)


FRAMES_PER_POSITION = 1024  # 20 s of the 50 Hz camera, averaged while the stage stands still
# Renders of the twin at the estimate per position, at most; the loop stops once the estimate comes
# back to a configuration rendered. One is not enough after a rotation (docs/results.md).
LOOP_RENDERS = 3
# Cycles samples of the twin's renders (the marker's box only) and of the simulated "real" frames'
# marker box (the rest of the frame gets `samples`): a real camera has no Monte Carlo noise, so
# the simulated scene is made clean where the mapping looks. Adaptive: a pixel stops at
# NOISE_THRESHOLD, so the marker's edges get the samples (docs/results.md).
TWIN_SAMPLES = 4096
MARKER_SAMPLES = 4096
NOISE_THRESHOLD = 0.005
# The twin's search renders each view once; the view the frame fits best gets SETTLED_TAKES more
# renders with other seeds, averaged; the simulated chamber is CAPTURE_REPEATS renders averaged,
# as the real one has no Monte Carlo noise (docs/results.md: what each costs in depth).
TWIN_REPEATS = 1
SETTLED_TAKES = 5
CAPTURE_REPEATS = 6


def clean_radiance(rig, path, samples, seed, repeats=1):
    """A linear render of the IR camera (float32, H x W) with little Monte Carlo noise on the
    marker: the frame at `samples`, its marker box again at MARKER_SAMPLES (`repeats` renders
    averaged), pasted in."""
    import cv2

    from . import frame_mapping
    from .blender import render, rig as rig_module
    from .conventions import grey_from_colour

    def linear(p):
        image = cv2.imread(p, cv2.IMREAD_UNCHANGED)
        if image is None:
            raise OSError(f"could not read {p}")
        return grey_from_colour(image, "BGR")

    setup, _ = rig_module.setup_of(rig)
    render.render_ir(path, samples=samples, seed=seed)
    frame = linear(path)
    box = frame_mapping.marker_pixel_box(setup, rig_module.joint_values(rig))
    if box is not None:
        box_path = path.replace(".exr", "_marker.exr")
        render.render_ir(box_path, samples=MARKER_SAMPLES, seed=7919 + 16 * seed, region=box, noise_threshold=NOISE_THRESHOLD,
                         per_light=True, repeats=repeats)
        x0, y0, x1, y1 = box
        frame[y0:y1, x0:x1] = linear(box_path)[y0:y1, x0:x1]
        cv2.imwrite(path, frame)
    return frame


def run(rig, out_dir, samples, seed=0, say=print):
    """Captured frames (IR camera model on) at home and after each move, mapped against the twin's
    reference at home; the measured move against the true one. At each position the stage stands
    still for FRAMES_PER_POSITION frames, each with its own camera noise, averaged by the
    temporal noise filter (semtwin.StaticFrameAverage) before mapping, then corrected against
    LOOP_RENDERS renders of the twin at the estimate and SETTLED_TAKES more of the best view.
    `seed` picks every noise (the scenes' and the twin's Monte Carlo seeds, the camera's):
    another seed is the same experiment with independent noise. The table goes to
    paper_experiment.json in out_dir too."""
    import json

    import cv2

    from .blender import rig as rig_module
    from ._native import SMALL_MARKER_HESSIAN_THRESHOLD as HESSIAN_THRESHOLD
    from .blender.map_run import TwinCamera
    from .registration import CameraRegistration

    setup, kin = rig_module.setup_of(rig)
    home = kin.home()
    camera = TwinCamera(rig, max(samples, TWIN_SAMPLES), out_dir, noise_threshold=NOISE_THRESHOLD, per_light=True,
                        repeats=TWIN_REPEATS, seed=100 * TwinCamera.SEEDS_PER_TAKE * seed)
    image, mask = camera(home)
    reference = _native.build_reference_map(setup, image, mask, home, HESSIAN_THRESHOLD)
    say(f"reference map at home: {reference.size} marker features, {reference.surface_pixels} textured pixels")

    def measure(joints, name, seed):
        rig_module.set_joints(rig, joints, limit_motion=False)  # the truth, as the real stage went
        linear_path = os.path.join(out_dir, f"captured_{name}_radiance.exr")
        linear = clean_radiance(rig, linear_path, max(samples, 32), seed, CAPTURE_REPEATS)
        rig_module.set_joints(rig, home, limit_motion=False)
        averager = _native.StaticFrameAverage(max_frames=FRAMES_PER_POSITION, setup=setup)
        for k in range(FRAMES_PER_POSITION):
            frame = _native.simulate_ir_capture(linear, seed=seed * 1000 + k)
            if k == 0:
                cv2.imwrite(os.path.join(out_dir, f"captured_{name}.png"), frame)
            averaged = averager.push(frame)
        mapper = _native.FrameMapper(setup, reference, home, hessian_threshold=HESSIAN_THRESHOLD)
        # Then once against the twin rendered at the estimate: what the view changes (the cubes'
        # shadows, which stay with the illuminator, the faces' shading) is rendered, not guessed.
        return mapper.process_with_render_loop(averaged, camera, LOOP_RENDERS, SETTLED_TAKES)

    first_seed = 500 + 100 * seed  # the positions' seeds: home's, then one per move
    before = measure(home, "home", first_seed)
    if before["status"] == "lost":
        say(f"home frame lost: {before['message']}")
        return []
    # The operator knows the stage is at home (its scales say so): that frame registers the camera
    # (semtwin.registration), and every later position is corrected by it before its joints.
    registration = CameraRegistration.at_known_configuration(kin, home, before["camera_from_marker"])
    dx, dy, dz = registration.offset_mm * 1000
    say(f"camera registered at home: the correction moves the marker ({dx:+.1f}, {dy:+.1f}, {dz:+.1f}) um "
         "in the camera frame (z: along the line of sight)")
    registered_home = registration.joints(before["camera_from_marker"], seed=before["joints"])
    rows = []
    true_home = kin.chamber_from_frame("marker", home)

    def displacement_error(joints_home, joints_after, truth):
        measured_move = (kin.chamber_from_frame("marker", joints_after)[:3, 3] -
                         kin.chamber_from_frame("marker", joints_home)[:3, 3])
        true_move = kin.chamber_from_frame("marker", truth)[:3, 3] - true_home[:3, 3]
        return measured_move, true_move, np.linalg.norm(measured_move - true_move)

    say("", f"{'move':18s} {'true':>9s} {'measured':>9s} {'error':>9s} {'rot. err':>9s} {'reproj.':>8s}  status"
         f"   {'unregistered':>12s}")
    for i, (label, change) in enumerate(PAPER_MOVES):
        truth = kin.validate(change)
        after = measure(truth, label.split()[0].replace(".", "_"), first_seed + 1 + i)
        if after["status"] == "lost":
            say(f"{label:18s} lost: {after['message']}")
            rows.append((label, None))
            continue
        joints_after = registration.joints(after["camera_from_marker"], seed=after["joints"])
        measured_move, true_move, error = displacement_error(registered_home, joints_after, truth)
        _, _, unregistered = displacement_error(before["joints"], after["joints"], truth)
        marker_after = kin.chamber_from_frame("marker", joints_after)
        marker_home = kin.chamber_from_frame("marker", registered_home)
        true_after = kin.chamber_from_frame("marker", truth)
        r_true = true_after[:3, :3] @ true_home[:3, :3].T
        r_meas = marker_after[:3, :3] @ marker_home[:3, :3].T
        rot_err = _native.rotation_angle_deg(r_true, r_meas)
        unit = "deg" if "deg" in label else "mm"
        if unit == "deg":
            name = label.split()[0]
            true_v = truth[name] - home[name]
            meas_v = (joints_after[name] - registered_home[name] + 180.0) % 360.0 - 180.0
        else:
            true_v, meas_v = np.linalg.norm(true_move), np.linalg.norm(measured_move)
        rows.append((label, {"true": true_v, "measured": meas_v, "translation_error_mm": error,
                             "unregistered_error_mm": unregistered, "rotation_error_deg": rot_err,
                             "reprojection_px": after["reprojection_px"], "status": after["status"],
                             "renders": after["renders"], "takes": after["takes"]}))
        say(f"{label:18s} {true_v:9.4f} {meas_v:9.4f} {error * 1000:7.1f} um {rot_err:7.3f} d "
             f"{after['reprojection_px']:6.3f}px  {after['status']:8s} {unregistered * 1000:9.1f} um")
    say(f"(error: the measured marker displacement against the true one, in the chamber, with the camera "
         f"registered at home; unregistered: without that correction; each position {FRAMES_PER_POSITION} "
         f"captured frames averaged; the paper: 0.4 mm measured for 0.5 mm, 19 deg, 11.6 px)")
    safe_writes.replace_atomically(os.path.join(out_dir, "paper_experiment.json"), json.dumps(
        {"seed": seed, "frames_per_position": FRAMES_PER_POSITION, "loop_renders": LOOP_RENDERS,
         "settled_takes": SETTLED_TAKES, "capture_repeats": CAPTURE_REPEATS, "twin_repeats": TWIN_REPEATS,
         "moves": [dict(move=label, **(row or {"status": "lost"})) for label, row in rows]}, indent=1))
    return rows
