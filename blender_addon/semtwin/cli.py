"""`scripts/semtwin`: the command line, run inside `blender --background` (see scripts/semtwin).

    semtwin build  --setup S --out scene.blend [--joints stage.x=12.5,...]
    semtwin render --setup S --joints stage.x=12.5,stage.tilt=10 --out frame.png
                   [--bit-depth 8|16] [--passes index,position,depth] [--samples N] [--view ir|overview]
    semtwin map    --setup S --frames DIR_OR_VIDEO --out track.csv [--save-blend out.blend] [--start stage.x=...]
                   [--register [N]] [--smooth]    native references, the live engine (the default)
    semtwin map    --reference cycles ... [--debug-dir DIR] [--render-loop N [--settled-takes N]] [--average N]
    semtwin follow --setup S --source SRC [--rate HZ|source|camera|fast] [--duration S] --out track.csv
    semtwin sequence --out-dir DIR [--count N] [--samples N]   simulated captured frames + truth.csv
    semtwin demo   [--setup S] [--out-dir DIR] [--seed N] [--precise]
    semtwin calibrate intrinsics|extrinsics|response ...   (calibrate_cli.py; docs/calibration.md)
    semtwin control --setup S --plant sim[:SEED] --targets targets.csv --out control.csv [--log control.log]
                                                 the set-points driven onto the stage (control)
"""

import argparse
import os
import sys

import numpy as np

from . import safe_writes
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
    from .blender import map_run

    chosen = [o for o in CYCLES_ONLY if getattr(args, o) != _parser_defaults("map")[o]]
    if args.reference == "native":
        if chosen:
            raise ValueError("--" + chosen[0].replace("_", "-") + " needs Cycles references: add --reference cycles")
        map_run.run_map_live(args.setup, args.frames, args.out, save_blend=args.save_blend,
                               start=parse_joint_assignments(args.start), register=args.register, smooth=args.smooth,
                               say=_say, keep_results=False)
        return
    if args.smooth:
        raise ValueError("--smooth is the live engine's motion filter: it needs --reference native")
    if args.settled_takes < 0:
        raise ValueError(f"--settled-takes must be 0 or more, got {args.settled_takes}")
    if args.settled_takes and args.render_loop < 1:
        raise ValueError("--settled-takes refines the render loop's best view: give --render-loop N too")
    map_run.run_map(args.setup, args.frames, args.out, save_blend=args.save_blend, debug_dir=args.debug_dir,
                    start=parse_joint_assignments(args.start), max_renders=args.render_loop,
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


def cmd_sequence(args):
    from . import sequences
    from .blender import rig as rig_module

    out_dir = os.path.abspath(args.out_dir)
    os.makedirs(out_dir, exist_ok=True)
    rig = _rig_at(args.setup, "")
    _, kin = rig_module.setup_of(rig)
    trajectory = sequences.stage_trajectory(args.count, kin)
    for i, q in enumerate(trajectory):
        sequences.render_captured(rig, q, os.path.join(out_dir, f"frame_{i:04d}.png"), args.samples, seed=1000 + i)
        print(f"rendered frame {i + 1}/{len(trajectory)}", file=sys.stderr, flush=True)
    sequences.write_truth(os.path.join(out_dir, "truth.csv"), kin.joints_moving("marker"), trajectory)
    _say(f"{len(trajectory)} captured frames (IR camera model on) and truth.csv in {out_dir}")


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
    from . import paper_experiment

    rig = _rig_at(args.setup, "")
    blend = os.path.join(out_dir, "chamber.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
    _say(f"set-up: {args.setup}", f"scene: {blend}", f"joints (home): {_joint_line(rig)}")
    args.out, args.passes, args.view = os.path.join(out_dir, "ir_home.png"), "index,position,depth", "ir"
    _render(args, rig)
    args.out, args.passes, args.view = os.path.join(out_dir, "overview.png"), "", "overview"
    _render(args, rig)
    _say("", "== mapping simulated captured frames (IR camera model on)")
    paper_experiment.run(rig, out_dir, args.samples, args.seed, say=_say)


def _setup_option(sp, default=REFERENCE_SETUP, what="the reference"):
    sp.add_argument("--setup", default=default, help=f"set-up description (JSON); default: {what}")


def _start_option(sp):
    sp.add_argument("--start", default="", help="the configuration the frames start near (default: home)")


def _setup_and_joints_options(sp):
    _setup_option(sp)
    sp.add_argument("--joints", default="", help="joint values, e.g. stage.x=12.5,stage.tilt=10 (mm, degrees); "
                                                  "joints not named stay at home")


def _rendering_options(sp):
    sp.add_argument("--bit-depth", type=int, default=8, choices=(8, 16), help="PNG bit depth")
    sp.add_argument("--passes", default="", help="extra EXR passes: any of index,position,depth")
    sp.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
    sp.add_argument("--per-light", action="store_true",
                    help="render each light alone and add them (less noise where one light dominates)")
    sp.add_argument("--repeats", type=int, default=1,
                    help="average N renders with independent seeds (sqrt(N) less Monte Carlo noise)")


def _add_build(sub):
    b = sub.add_parser("build", help="build the rigged chamber and save it as a .blend")
    _setup_and_joints_options(b)
    b.add_argument("--out", required=True, help="the .blend to write")
    b.set_defaults(run=cmd_build)


def _add_render(sub):
    r = sub.add_parser("render", help="render the virtual IR camera at a configuration")
    _setup_and_joints_options(r)
    _rendering_options(r)
    r.add_argument("--out", required=True, help="output image: .png (grey) or .exr (float)")
    r.add_argument("--view", default="ir", choices=("ir", "overview"), help="the IR camera or a free overview")
    r.add_argument("--sensor", choices=("ir",), default=None,
                   help="pass the render through the analogue IR camera model: a realistic 'captured' frame")
    r.add_argument("--sensor-seed", type=int, default=1, help="noise seed of the sensor model")
    r.set_defaults(run=cmd_render)


def _add_map(sub):
    mp = sub.add_parser("map", help="map captured frames onto the rig (the mapping; docs/mapping.md)")
    _setup_option(mp)
    mp.add_argument("--frames", required=True, help="a folder of images, one image, a video file or a device")
    mp.add_argument("--out", required=True, help="track.csv to write")
    mp.add_argument("--save-blend", default=None, help="save the rig with the mapped joints as keyframes")
    mp.add_argument("--debug-dir", default=None, help="write correspondence and reprojection images here")
    _start_option(mp)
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


def _add_follow(sub):
    fo = sub.add_parser("follow", help="follow a camera (or a recording replayed as one) live: track.csv as it goes")
    _setup_option(fo)
    fo.add_argument("--source", required=True,
                    help="a device number, /dev/videoN, a video file, an image folder or a GStreamer pipeline")
    fo.add_argument("--rate", default="camera",
                    help="replay rate of recordings: frames per second, 'source' (a video's own), 'camera' (the "
                         "set-up's, the default) or 'fast'")
    fo.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    _start_option(fo)
    fo.add_argument("--no-smooth", action="store_true", help="no motion filter: every frame's own estimate")
    fo.add_argument("--register", type=int, nargs="?", const=25, default=0, metavar="N",
                    help="the set-up stands at --start (e.g. home, read on the stage's scales) for the first N frames "
                         "(25 if not given): they register the camera, and later frames are mapped with it")
    fo.add_argument("--out", required=True, help="track.csv to write")
    fo.set_defaults(run=cmd_follow)


def _add_sequence(sub):
    sq = sub.add_parser("sequence", help="render a simulated captured sequence through the stage's joints")
    _setup_option(sq)
    sq.add_argument("--out-dir", required=True, help="folder for the frames and truth.csv")
    sq.add_argument("--count", type=int, default=100, help="how many frames")
    sq.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
    # --frames is map's frame source; sequence's count was once spelled so: refused with the new name.
    sq.add_argument("--frames", dest="frames_count", default=None, help=argparse.SUPPRESS)
    sq.set_defaults(run=cmd_sequence)


def _add_control(sub):
    co = sub.add_parser("control", help="drive the stage to each set-point of targets.csv, the camera closing the "
                                        "loop (docs/control.md)")
    _setup_option(co, os.path.join(ROOT, "scenes", "hitachi_s4500_motorised.json"),
                 "the reference set-up's motorised variant (a set-up with actuators)")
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


def _add_demo(sub):
    d = sub.add_parser("demo", help="the main job on the reference set-up")
    _setup_option(d)
    d.add_argument("--out-dir", default=os.path.join(ROOT, "out", "demo"),
                   help="where the demo writes (default: out/demo)")
    d.add_argument("--seed", type=int, default=0,
                   help="the noise of the experiment (scenes' and twin's renders, camera): another seed repeats it "
                        "with independent noise")
    d.add_argument("--precise", action="store_true",
                   help="the paper's experiment at the precision protocol (1024 frames a position, Cycles references "
                        "at up to 4096 samples, the render loop): about an hour on 2 cores, a few um")
    _rendering_options(d)
    d.set_defaults(run=cmd_demo)


def _parser():
    p = argparse.ArgumentParser(prog="semtwin", description="semtwin: digital twin of an SEM nanomanipulation station")
    sub = p.add_subparsers(dest="command", required=True)
    _add_build(sub)
    _add_render(sub)
    _add_map(sub)
    _add_follow(sub)
    _add_sequence(sub)
    _add_control(sub)
    _add_demo(sub)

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
    # Ctrl-C, kill and a closed terminal end a run through its `finally` blocks: the rows and
    # keyframes so far are published (safe_writes), never half a file.
    safe_writes.raise_on_termination()
    try:
        check_arguments(args)
        args.run(args)
    except ValueError as error:  # bad input: say what was wrong, no traceback
        print(f"semtwin: error: {error}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt as interrupt:
        print(f"semtwin: interrupted ({interrupt.args[0] if interrupt.args else 'SIGINT'}): the rows so far "
              f"are written", file=sys.stderr, flush=True)
        return safe_writes.exit_status(interrupt)
    return 0
