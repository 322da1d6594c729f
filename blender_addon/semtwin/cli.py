"""`scripts/semtwin`: the command line, run inside `blender --background` (see scripts/semtwin).

    semtwin build  --setup S --out scene.blend [--joints stage.x=12.5,...]
    semtwin render --setup S --joints stage.x=12.5,stage.tilt=10 --out frame.png
                   [--bit-depth 8|16] [--passes index,position,depth] [--samples N] [--view ir|overview]
    semtwin map    --setup S --frames DIR_OR_VIDEO --out track.csv [--save-blend out.blend] [--start stage.x=...]
                   [--register [N]] [--smooth]    native references, the live engine (the default)
    semtwin map    --reference cycles ... [--debug-dir DIR] [--render-loop N [--settled-takes N]] [--average N]
    semtwin follow --setup S --source SRC [--rate HZ|source|camera|fast] [--duration S] --out track.csv
    semtwin sequence --out-dir DIR [--frames N] [--samples N]   simulated captured frames + truth.csv
    semtwin demo   [--setup S] [--out-dir DIR] [--seed N] [--precise]
    semtwin calibrate intrinsics|extrinsics|response ...   (calibrate_cli.py; docs/calibration.md)
    semtwin control --setup S --plant sim[:SEED] --targets targets.csv --out control.csv [--log control.log]
                                                 architecture B: the set-points driven onto the stage
"""

import argparse
import os
import sys

import numpy as np

from .cli_checks import check_arguments
from .joint_args import parse_joint_assignments

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REFERENCE_SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")


def _say(*lines):
    for line in lines:
        print(line, flush=True)


def _format_K(K):
    rows = ["  [" + ", ".join(f"{v:12.6f}" for v in row) + "]" for row in np.asarray(K)]
    return "K (pixels, OpenCV convention: pixel centres at integers) =\n" + "\n".join(rows)


def _rig_at(setup_path, joints_text):
    from .blender import rig as rig_module

    rig = rig_module.build_rig(setup_path)
    values = parse_joint_assignments(joints_text)
    if values:
        rig_module.set_joints(rig, values)
    return rig


def cmd_build(args):
    import bpy

    rig = _rig_at(args.setup, args.joints)
    out = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=out, check_existing=False)
    _say(f"scene: {out}", f"joints: {_joint_line(rig)}")


def _joint_line(rig):
    from .blender import rig as rig_module

    return ", ".join(f"{k}={v:g}" for k, v in rig_module.joint_values(rig).items())


def _render(args, rig):
    import bpy

    from .blender import render

    if args.view == "overview":
        result = render.render_overview(args.out, samples=max(args.samples, 32))
        _say(f"overview: {result['image']} ({result['seconds']:.1f} s)")
        return result
    passes = [p.strip() for p in (args.passes or "").split(",") if p.strip()]
    result = render.render_ir(args.out, bit_depth=args.bit_depth, passes=passes, samples=args.samples,
                              sensor=getattr(args, "sensor", None), sensor_seed=getattr(args, "sensor_seed", 1),
                              per_light=getattr(args, "per_light", False), repeats=getattr(args, "repeats", 1))
    _say(f"image: {result['image']}")
    for name, path in result["passes"].items():
        _say(f"{name} pass: {path}")
    _say(f"sidecar: {result['sidecar']}",
         f"render: {result['seconds']:.2f} s, {args.samples} samples, Cycles CPU, "
         f"{bpy.context.scene.render.resolution_x}x{bpy.context.scene.render.resolution_y}")
    _say(_format_K(result["K"]))
    return result


def cmd_render(args):
    rig = _rig_at(args.setup, args.joints)
    _say(f"joints: {_joint_line(rig)}")
    _render(args, rig)


# map's options that only the Cycles reference path has: any of them chooses it.
CYCLES_ONLY = ("render_loop", "settled_takes", "average", "noise_threshold", "per_light", "repeats", "samples",
               "debug_dir")


def cmd_map(args):
    from .blender import track_run

    chosen = [o for o in CYCLES_ONLY if getattr(args, o) != _parser_defaults("map")[o]]
    if args.reference == "native":
        if chosen:
            raise ValueError("--" + chosen[0].replace("_", "-") + " needs Cycles references: add --reference cycles")
        track_run.run_map_live(args.setup, args.frames, args.out, save_blend=args.save_blend,
                               start=parse_joint_assignments(args.start), register=args.register, smooth=args.smooth,
                               say=_say, keep_results=False)
        return
    if args.smooth:
        raise ValueError("--smooth is the live engine's motion filter: it needs --reference native")
    if args.settled_takes < 0:
        raise ValueError(f"--settled-takes must be 0 or more, got {args.settled_takes}")
    if args.settled_takes and args.render_loop < 1:
        raise ValueError("--settled-takes refines the render loop's best view: give --render-loop N too")
    track_run.run_map(args.setup, args.frames, args.out, save_blend=args.save_blend, debug_dir=args.debug_dir,
                      start=parse_joint_assignments(args.start), render_loop=args.render_loop,
                      samples=args.samples, average=args.average, noise_threshold=args.noise_threshold,
                      per_light=args.per_light, repeats=args.repeats, register=args.register,
                      settled_takes=args.settled_takes, say=_say)


def cmd_follow(args):
    from . import live

    if args.register < 0:
        raise ValueError(f"--register {args.register}: give a number of frames (0: no registration)")
    live.follow(args.setup, args.source, args.out, rate=args.rate, duration=args.duration,
                start=parse_joint_assignments(args.start), smooth=not args.no_smooth, register_frames=args.register,
                say=_say, keep_results=False)


def cmd_control(args):
    from . import control

    options = dict(tolerance_mm=args.tolerance_mm, tolerance_deg=args.tolerance_deg, settle_frames=args.settle_frames,
                   max_moves=args.max_moves)
    if args.camera:
        options["camera"] = args.camera
    control.run_control(args.setup, args.plant, args.targets, args.out, log_path=args.log, say=_say, **options)


def _parser_defaults(command):
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: a.default for a in sub.choices[command]._actions}


def stage_trajectory(count, kin):
    """A smooth trajectory through the marker's joints around home (mm, degrees), one dict per frame."""
    names = kin.joints_moving("marker")
    home = kin.home()
    amplitude = {"stage.x": 1.5, "stage.y": 1.2, "stage.z": 1.0, "stage.rz": 12.0, "stage.tilt": 6.0}
    out = []
    for i in range(count):
        t = i / max(1, count - 1)
        values = {}
        for k, name in enumerate(names):
            a = amplitude.get(name, 0.0)
            # Starts at home (where the reference is), every joint at its own pace; the stage tilts one way.
            wave = np.sin(2 * np.pi * t * (1 + 0.3 * k))
            values[name] = home[name] + a * (abs(wave) if name == "stage.tilt" else wave)
        out.append(kin.validate(values))
    return out


def render_captured(rig, joints, path, samples, seed):
    from .blender import render, rig as rig_module

    rig_module.set_joints(rig, joints, limit_motion=False)  # the truth, as the real stage went
    return render.render_ir(path, samples=samples, sensor="ir", sensor_seed=seed)


def write_truth(path, names, configurations):
    import csv

    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["frame", *names])
        for i, q in enumerate(configurations):
            w.writerow([i, *(f"{q[n]:.6f}" for n in names)])


def cmd_sequence(args):
    from .blender import rig as rig_module

    out_dir = os.path.abspath(args.out_dir)
    os.makedirs(out_dir, exist_ok=True)
    rig = _rig_at(args.setup, "")
    _, kin = rig_module.setup_of(rig)
    trajectory = stage_trajectory(args.frames, kin)
    for i, q in enumerate(trajectory):
        render_captured(rig, q, os.path.join(out_dir, f"frame_{i:04d}.png"), args.samples, seed=1000 + i)
        print(f"rendered frame {i + 1}/{len(trajectory)}", file=sys.stderr, flush=True)
    write_truth(os.path.join(out_dir, "truth.csv"), kin.joints_moving("marker"), trajectory)
    _say(f"{len(trajectory)} captured frames (IR camera model on) and truth.csv in {out_dir}")


PAPER_MOVES = (  # the paper's experiment (a 0.5 mm stage move) and one move of each other stage joint
    ("stage.x +0.5 mm", {"stage.x": 13.0}),
    ("stage.y +0.5 mm", {"stage.y": 13.0}),
    ("stage.z +0.5 mm", {"stage.z": 15.5}),
    ("stage.rz +2 deg", {"stage.rz": 2.0}),
    ("stage.tilt +2 deg", {"stage.tilt": 2.0}),
)


FRAMES_PER_POSITION = 1024  # 20 s of the 50 Hz camera, averaged while the stage stands still
# Renders of the twin at the estimate per position (closing the loop), at most: it stops once the
# estimate comes back to a configuration rendered. One is not enough: after a rotation the first
# estimate can be a step off (tilt 1.5 for 2.0 degrees), and a render there shades and shadows the
# cubes differently, which cost 20 um of depth.
LOOP_RENDERS = 3
# Cycles samples: of the twin's own renders (the box around the marker only), and of the simulated
# "real" frames, whose marker box gets MARKER_SAMPLES (the rest of the frame `samples`): a real
# camera has no Monte Carlo noise, so the simulated scene's radiance is made clean where it counts.
# Both adaptive (render.configure_cycles): a pixel stops at NOISE_THRESHOLD, so the marker's
# edges get up to 4096 samples and its flat faces far fewer. At home, against 1024 fixed samples
# in the same time or a little more, that cut the edges' noise 3.5-fold and the depth found
# between two renders from 5-22 um to 4-7 um.
TWIN_SAMPLES = 4096
MARKER_SAMPLES = 4096
NOISE_THRESHOLD = 0.005
# Monte Carlo noise left after adaptive sampling moves the depth found by about 6 um (sigma) per
# render, in the twin's render and in the "real" scene's alike (four seeds of each at home and at
# z). The twin's search renders each view once; the view the frame fits best is then rendered
# SETTLED_TAKES more times with other seeds and averaged (the render loop's settled takes), so
# the final comparison is against six renders' mean. The simulated scene stands for the real
# chamber, which has no Monte Carlo noise: CAPTURE_REPEATS renders of it are averaged.
TWIN_REPEATS = 1
SETTLED_TAKES = 5
CAPTURE_REPEATS = 6


def clean_radiance(rig, path, samples, seed, repeats=1):
    """A linear render of the IR camera (float32, H x W) with little Monte Carlo noise on the
    marker: the frame at `samples`, its marker box again at MARKER_SAMPLES (`repeats` renders
    averaged), pasted in."""
    import cv2

    from . import track
    from .blender import render, rig as rig_module
    from .conventions import grey_from_colour

    def linear(p):
        image = cv2.imread(p, cv2.IMREAD_UNCHANGED)
        if image is None:
            raise OSError(f"could not read {p}")
        return grey_from_colour(image, "BGR")

    setup, kin = rig_module.setup_of(rig)
    render.render_ir(path, samples=samples, seed=seed)
    frame = linear(path)
    box = track.marker_pixel_box(setup, kin, rig_module.joint_values(rig))
    if box is not None:
        box_path = path.replace(".exr", "_marker.exr")
        render.render_ir(box_path, samples=MARKER_SAMPLES, seed=7919 + 16 * seed, region=box, noise_threshold=NOISE_THRESHOLD,
                         per_light=True, repeats=repeats)
        x0, y0, x1, y1 = box
        frame[y0:y1, x0:x1] = linear(box_path)[y0:y1, x0:x1]
        cv2.imwrite(path, frame)
    return frame


def paper_experiment(rig, out_dir, samples, seed=0):
    """Captured frames (IR camera model on) at home and after each move, mapped against the twin's
    reference at home; the measured move against the true one. At each position the stage stands
    still for FRAMES_PER_POSITION frames, each with its own camera noise, averaged by the
    temporal noise filter (semtwin.FrameAverage) before mapping, then corrected against
    LOOP_RENDERS renders of the twin at the estimate and SETTLED_TAKES more of the best view.
    `seed` picks every noise (the scenes' and the twin's Monte Carlo seeds, the camera's):
    another seed is the same experiment with independent noise. The table goes to
    paper_experiment.json in out_dir too."""
    import json

    import cv2

    from . import _native
    from .blender import rig as rig_module
    from .blender.track_run import HESSIAN_THRESHOLD, TwinCamera
    from .registration import CameraRegistration

    setup, kin = rig_module.setup_of(rig)
    home = kin.home()
    camera = TwinCamera(rig, max(samples, TWIN_SAMPLES), out_dir, noise_threshold=NOISE_THRESHOLD, per_light=True,
                        repeats=TWIN_REPEATS, seed=100 * TwinCamera.SEEDS_PER_TAKE * seed)
    image, mask = camera(home)
    reference = _native.build_reference_map(setup, image, mask, home, HESSIAN_THRESHOLD)
    _say(f"reference map at home: {reference.size} marker features, {reference.surface_pixels} textured pixels")

    def measure(joints, name, seed):
        rig_module.set_joints(rig, joints, limit_motion=False)  # the truth, as the real stage went
        linear_path = os.path.join(out_dir, f"captured_{name}_radiance.exr")
        linear = clean_radiance(rig, linear_path, max(samples, 32), seed, CAPTURE_REPEATS)
        rig_module.set_joints(rig, home, limit_motion=False)
        averager = _native.FrameAverage(max_frames=FRAMES_PER_POSITION, setup=setup)
        for k in range(FRAMES_PER_POSITION):
            frame = _native.simulate_ir_capture(linear, seed=seed * 1000 + k)
            if k == 0:
                cv2.imwrite(os.path.join(out_dir, f"captured_{name}.png"), frame)
            averaged = averager.push(frame)
        mapper = _native.Mapper(setup, reference, home, hessian_threshold=HESSIAN_THRESHOLD)
        # Then once against the twin rendered at the estimate: what the view changes (the cubes'
        # shadows, which stay with the illuminator, the faces' shading) is rendered, not guessed.
        return mapper.process_with_render_loop(averaged, camera, LOOP_RENDERS, SETTLED_TAKES)

    first_seed = 500 + 100 * seed  # the positions' seeds: home's, then one per move
    before = measure(home, "home", first_seed)
    if before["status"] == "lost":
        _say(f"home frame lost: {before['message']}")
        return []
    # The operator knows the stage is at home (its scales say so): that frame registers the camera
    # (semtwin.registration), and every later position is corrected by it before its joints.
    registration = CameraRegistration.at_known_configuration(kin, home, before["camera_from_marker"])
    dx, dy, dz = registration.offset_mm * 1000
    _say(f"camera registered at home: the correction moves the marker ({dx:+.1f}, {dy:+.1f}, {dz:+.1f}) um "
         "in the camera frame (z: along the line of sight)")
    registered_home = registration.joints(before["camera_from_marker"], seed=before["joints"])
    rows = []
    true_home = kin.chamber_from_frame("marker", home)

    def displacement_error(joints_home, joints_after, truth):
        measured_move = (kin.chamber_from_frame("marker", joints_after)[:3, 3] -
                         kin.chamber_from_frame("marker", joints_home)[:3, 3])
        true_move = kin.chamber_from_frame("marker", truth)[:3, 3] - true_home[:3, 3]
        return measured_move, true_move, np.linalg.norm(measured_move - true_move)

    _say("", f"{'move':18s} {'true':>9s} {'measured':>9s} {'error':>9s} {'rot. err':>9s} {'reproj.':>8s}  status"
         f"   {'unregistered':>12s}")
    for i, (label, change) in enumerate(PAPER_MOVES):
        truth = kin.validate(change)
        after = measure(truth, label.split()[0].replace(".", "_"), first_seed + 1 + i)
        if after["status"] == "lost":
            _say(f"{label:18s} lost: {after['message']}")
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
        rot_err = np.degrees(np.arccos(np.clip((np.trace(r_true.T @ r_meas) - 1) / 2, -1, 1)))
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
        _say(f"{label:18s} {true_v:9.4f} {meas_v:9.4f} {error * 1000:7.1f} um {rot_err:7.3f} d "
             f"{after['reprojection_px']:6.3f}px  {after['status']:8s} {unregistered * 1000:9.1f} um")
    _say(f"(error: the measured marker displacement against the true one, in the chamber, with the camera "
         f"registered at home; unregistered: without that correction; each position {FRAMES_PER_POSITION} "
         f"captured frames averaged; the paper: 0.4 mm measured for 0.5 mm, 19 deg, 11.6 px)")
    with open(os.path.join(out_dir, "paper_experiment.json"), "w", encoding="utf-8") as f:
        json.dump({"seed": seed, "frames_per_position": FRAMES_PER_POSITION, "loop_renders": LOOP_RENDERS,
                   "settled_takes": SETTLED_TAKES, "capture_repeats": CAPTURE_REPEATS, "twin_repeats": TWIN_REPEATS,
                   "moves": [dict(move=label, **(row or {"status": "lost"})) for label, row in rows]}, f, indent=1)
    return rows


def cmd_demo(args):
    import bpy

    if args.seed < 0:
        raise ValueError(f"--seed must be 0 or more, got {args.seed}")
    out_dir = os.path.abspath(args.out_dir)
    os.makedirs(out_dir, exist_ok=True)
    if not args.precise:
        from . import quick_demo

        quick_demo.run(args.setup, out_dir, seed=args.seed, say=_say)
        return
    rig = _rig_at(args.setup, "")
    blend = os.path.join(out_dir, "chamber.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
    _say(f"set-up: {args.setup}", f"scene: {blend}", f"joints (home): {_joint_line(rig)}")
    args.out, args.passes, args.view = os.path.join(out_dir, "ir_home.png"), "index,position,depth", "ir"
    _render(args, rig)
    args.out, args.passes, args.view = os.path.join(out_dir, "overview.png"), "", "overview"
    _render(args, rig)
    _say("", "== architecture A on simulated captured frames (IR camera model on)")
    paper_experiment(rig, out_dir, args.samples, args.seed)


def _parser():
    p = argparse.ArgumentParser(prog="semtwin", description="semtwin: digital twin of an SEM nanomanipulation station")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--setup", default=REFERENCE_SETUP, help="set-up description (JSON); default: the reference")
        sp.add_argument("--joints", default="", help="joint values, e.g. stage.x=12.5,stage.tilt=10 (mm, degrees); "
                                                      "joints not named stay at home")

    def rendering(sp):
        sp.add_argument("--bit-depth", type=int, default=8, choices=(8, 16), help="PNG bit depth")
        sp.add_argument("--passes", default="", help="extra EXR passes: any of index,position,depth")
        sp.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
        sp.add_argument("--per-light", action="store_true",
                        help="render each light alone and add them (less noise where one light dominates)")
        sp.add_argument("--repeats", type=int, default=1,
                        help="average N renders with independent seeds (sqrt(N) less Monte Carlo noise)")

    b = sub.add_parser("build", help="build the rigged chamber and save it as a .blend")
    common(b)
    b.add_argument("--out", required=True, help="the .blend to write")
    b.set_defaults(run=cmd_build)

    r = sub.add_parser("render", help="render the virtual IR camera at a configuration")
    common(r)
    rendering(r)
    r.add_argument("--out", required=True, help="output image: .png (grey) or .exr (float)")
    r.add_argument("--view", default="ir", choices=("ir", "overview"), help="the IR camera or a free overview")
    r.add_argument("--sensor", choices=("ir",), default=None,
                   help="pass the render through the analogue IR camera model: a realistic 'captured' frame")
    r.add_argument("--sensor-seed", type=int, default=1, help="noise seed of the sensor model")
    r.set_defaults(run=cmd_render)

    mp = sub.add_parser("map", help="architecture A: map captured frames onto the rig")
    mp.add_argument("--setup", default=REFERENCE_SETUP)
    mp.add_argument("--frames", required=True, help="a folder of images, one image, a video file or a device")
    mp.add_argument("--out", required=True, help="track.csv to write")
    mp.add_argument("--save-blend", default=None, help="save the rig with the mapped joints as keyframes")
    mp.add_argument("--debug-dir", default=None, help="write correspondence and reprojection images here")
    mp.add_argument("--start", default="", help="the configuration the frames start near (default: home)")
    mp.add_argument("--render-loop", type=int, default=0,
                    help="correct each frame against up to N renders of the twin at the estimate (slow, precise)")
    mp.add_argument("--settled-takes", type=int, default=0,
                    help="with --render-loop: render the view the frame fits best N more times with other seeds, "
                         "average them and match the frame against the mean (less Monte Carlo noise where it counts)")
    mp.add_argument("--samples", type=int, default=256,
                    help="Cycles samples of the twin's renders (of the box around the marker only; "
                         "with --noise-threshold, each pixel's maximum)")
    mp.add_argument("--noise-threshold", type=float, default=None,
                    help="adaptive sampling of the twin's renders: a pixel stops once its noise is below this "
                         "(e.g. 0.005 with --samples 4096: the marker's edges get the samples)")
    mp.add_argument("--per-light", action="store_true",
                    help="render the twin one light at a time and add them (see `semtwin render --per-light`)")
    mp.add_argument("--repeats", type=int, default=1,
                    help="average N renders of the twin with independent seeds (see `semtwin render --repeats`)")
    mp.add_argument("--register", type=int, nargs="?", const=1, default=0, metavar="N",
                    help="the first N frames (1 if not given) are at --start (e.g. home, read on the stage's "
                         "scales): they register the camera, and later frames are mapped with it")
    mp.add_argument("--average", type=int, default=1,
                    help="temporal noise filter: average up to N frames while the scene stays still")
    mp.add_argument("--reference", choices=("native", "cycles"), default="native",
                    help="the twin's references: rendered natively beside the mapping (fast, the default) or by "
                         "Cycles, the mapping waiting for each (slow; --render-loop, --average, --samples ... need it)")
    mp.add_argument("--smooth", action="store_true",
                    help="the live engine's motion filter over the frames, taken at the camera's rate")
    mp.set_defaults(run=cmd_map)

    fo = sub.add_parser("follow", help="follow a camera (or a recording replayed as one) live: track.csv as it goes")
    fo.add_argument("--setup", default=REFERENCE_SETUP)
    fo.add_argument("--source", required=True,
                    help="a device number, /dev/videoN, a video file, an image folder or a GStreamer pipeline")
    fo.add_argument("--rate", default="camera",
                    help="replay rate of recordings: frames per second, 'source' (a video's own), 'camera' (the "
                         "set-up's, the default) or 'fast'")
    fo.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    fo.add_argument("--start", default="", help="the configuration the frames start near (default: home)")
    fo.add_argument("--no-smooth", action="store_true", help="no motion filter: every frame's own estimate")
    fo.add_argument("--register", type=int, nargs="?", const=25, default=0, metavar="N",
                    help="the set-up stands at --start (e.g. home, read on the stage's scales) for the first N frames "
                         "(25 if not given): they register the camera, and later frames are mapped with it")
    fo.add_argument("--out", required=True, help="track.csv to write")
    fo.set_defaults(run=cmd_follow)

    sq = sub.add_parser("sequence", help="render a simulated captured sequence through the stage's joints")
    sq.add_argument("--setup", default=REFERENCE_SETUP)
    sq.add_argument("--out-dir", required=True)
    sq.add_argument("--frames", type=int, default=100)
    sq.add_argument("--samples", type=int, default=16)
    sq.set_defaults(run=cmd_sequence)

    co = sub.add_parser("control", help="architecture B: drive the stage to each set-point of targets.csv, the camera "
                                        "closing the loop (docs/control.md)")
    co.add_argument("--setup", default=os.path.join(ROOT, "scenes", "hitachi_s4500_motorised.json"),
                    help="a set-up with actuators; default: the reference set-up's motorised variant")
    co.add_argument("--plant", default="sim", help="sim, sim:SEED (the simulated plant), tcp:HOST:PORT or "
                                                   "serial:PATH[:BAUD] (a controller speaking docs/control.md's protocol)")
    co.add_argument("--camera", default="", help="a real station's camera (a device, a pipeline); the simulated plant has its own")
    co.add_argument("--targets", required=True, help="CSV: a set-point per row, columns named by joint")
    co.add_argument("--out", required=True, help="control.csv to write")
    co.add_argument("--log", default=None, help="the command and measurement log (default: next to --out, .log)")
    co.add_argument("--tolerance-mm", type=float, default=0.004, help="settled when every prismatic joint is this close (mm)")
    co.add_argument("--tolerance-deg", type=float, default=0.02, help="... and every revolute joint this close (deg)")
    co.add_argument("--settle-frames", type=int, default=32, help="still frames averaged per measurement at rest")
    co.add_argument("--max-moves", type=int, default=8, help="moves (the first and its corrections) per set-point")
    co.set_defaults(run=cmd_control)

    d = sub.add_parser("demo", help="the main job on the reference set-up")
    d.add_argument("--setup", default=REFERENCE_SETUP)
    d.add_argument("--out-dir", default=os.path.join(ROOT, "out", "demo"))
    d.add_argument("--seed", type=int, default=0,
                   help="the noise of the experiment (scenes' and twin's renders, camera): another seed repeats it "
                        "with independent noise")
    d.add_argument("--precise", action="store_true",
                   help="the paper's experiment at the precision protocol (1024 frames a position, Cycles references "
                        "at up to 4096 samples, the render loop): about an hour on 2 cores, a few um")
    rendering(d)
    d.set_defaults(run=cmd_demo)

    from . import calibrate_cli

    calibrate_cli.add_parser(sub, REFERENCE_SETUP)
    return p


def main(argv=None):
    import bpy

    args = _parser().parse_args(argv)
    # A new file's cube, light, camera and world have no place in the chamber (nor in a saved
    # .blend). Removed, not reloaded: reading the factory settings again would re-scan add-ons.
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    for scene in bpy.data.scenes:
        scene.world = None
    for store in (bpy.data.meshes, bpy.data.lights, bpy.data.cameras, bpy.data.worlds):
        for block in list(store):
            if block.users == 0:
                store.remove(block)
    try:
        check_arguments(args)
        args.run(args)
    except ValueError as error:  # bad input: say what was wrong, no traceback
        print(f"semtwin: error: {error}", file=sys.stderr, flush=True)
        return 2
    return 0
