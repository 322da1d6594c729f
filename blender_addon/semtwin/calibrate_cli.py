"""`scripts/semtwin calibrate intrinsics|extrinsics|response`: the calibration commands (cli.py adds
them to its parser). Each writes its record (--out, JSON) and, with --write-setup, a set-up file
that carries it (semtwin.calibration.apply_to_setup: the original is untouched on any failure)."""
import os

import numpy as np

from . import calibration


def _say(*lines):
    for line in lines:
        print(line, flush=True)


def _finish(args, record, summary):
    out = calibration.write_json(args.out, record)
    _say(*summary, f"record: {out}")
    if args.write_setup:
        written = calibration.apply_to_setup(args.setup, record, args.write_setup)
        _say(f"set-up with the calibration: {written}")


def cmd_intrinsics(args):
    images = calibration.expand_images(args.images)
    board = calibration.parse_board(args.board)
    if not args.square_mm > 0:
        raise ValueError(f"--square-mm must be positive, got {args.square_mm}")
    r = calibration.intrinsics(images, board, args.square_mm, fix_aspect_ratio=args.fix_aspect_ratio,
                               min_views=args.min_views, corner_window=args.corner_window)
    K, s = np.asarray(r["K"]), r["sigma"]
    d = r["distortion"]
    lines = [f"views used: {len(r['views_used'])} of {len(images)}"
             + (f" (no board in {', '.join(os.path.basename(v) for v in r['views_without_board'])})"
                if r["views_without_board"] else ""),
             f"fx = {K[0, 0]:.3f} +- {s['fx']:.3f} px, fy = {K[1, 1]:.3f} +- {s['fy']:.3f} px",
             f"cx = {K[0, 2]:.3f} +- {s['cx']:.3f} px, cy = {K[1, 2]:.3f} +- {s['cy']:.3f} px",
             "distortion (k1 k2 p1 p2 k3) = " + " ".join(f"{v:.5f}+-{s[n]:.5f}" for v, n in
                                                          zip(d, ("k1", "k2", "p1", "p2", "k3"))),
             f"RMS reprojection error: {r['rms_px']:.4f} px (worst view {max(r['view_rms_px']):.3f} px)"]
    _finish(args, r, lines)


def _carrier_poses(args, images):
    if bool(args.joints) == bool(args.poses):
        raise ValueError("give the carrier's configurations: --joints joints.csv (stage joints, one row per image) "
                         "or --poses 'GLOB' (ViSP pose files, one per image)")
    if args.poses:
        poses = [calibration.read_visp_pose(p) for p in calibration.expand_images(args.poses, "--poses")]
    else:
        from . import _native

        setup = _native.load_setup(args.setup)
        rows = calibration.read_joint_table(args.joints)
        kin = _native.KinematicTree(setup)
        rows = [kin.validate(row) for row in rows]
        poses = calibration.stage_poses(setup, rows, args.stage_body)
    if len(poses) != len(images):
        raise ValueError(f"{len(images)} images but {len(poses)} carrier poses: one pose (or joint row) per image, "
                         "in the images' sorted order")
    return poses


def cmd_extrinsics(args):
    images = calibration.expand_images(args.images)
    board = calibration.parse_board(args.board)
    if args.intrinsics:
        K, distortion = calibration.read_intrinsics(args.intrinsics)
    else:
        from . import _native

        camera = _native.load_setup(args.setup).camera
        K, distortion = np.asarray(camera.K), list(camera.distortion)
    poses = _carrier_poses(args, images)
    hand = args.stage_body if args.joints else "hand"
    base = "chamber" if args.joints else "base"
    r = calibration.extrinsics(images, poses, K, distortion, board, args.square_mm, mounting=args.mounting,
                               base=base, hand=hand, corner_window=args.corner_window,
                               refine_intrinsics=args.refine_intrinsics)
    key = next(k for k in r if k.endswith("_from_camera"))
    pose = np.asarray(r[key])
    s = r["sigma_camera"]
    rpy = calibration.rpy_deg_from_rotation(pose[:3, :3])
    lines = [f"views used: {len(r['views_used'])} of {len(images)}",
             f"{key}: xyz = ({', '.join(f'{v:.3f}' for v in pose[:3, 3])}) mm +- "
             f"({', '.join(f'{v:.3f}' for v in s['translation_mm'])}) mm",
             f"   rpy = ({', '.join(f'{v:.3f}' for v in rpy)}) deg, rotation 1 sigma about x y z "
             f"({', '.join(f'{v:.4f}' for v in s['rotation_deg'])}) deg",
             f"RMS reprojection error: {r['rms_px']:.4f} px; per-view consistency: mean "
             f"{np.mean(r['view_translation_mm']):.3f} mm, {np.mean(r['view_rotation_deg']):.3f} deg"]
    _finish(args, r, lines)


def cmd_response(args):
    frames = calibration.expand_images(args.frames, "--frames")
    try:
        exposures = [float(v) for v in args.exposures.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--exposures {args.exposures!r}: expected numbers separated by commas") from None
    if len(exposures) != len(frames):
        raise ValueError(f"--frames matches {len(frames)} files but --exposures gives {len(exposures)} values: "
                         "one exposure per frame, in the frames' sorted order")
    r = calibration.response(frames, exposures)
    _finish(args, r, [f"gamma = {r['gamma']:.4f} +- {r['sigma']['gamma']:.4f} (value/255 = (exposure x radiance + "
                      f"black)^gamma), black level {r['black_level']:.4f}",
                      f"residual: {r['rms_255']:.2f} code values RMS over {r['pixels_used']} pixels"])


def add_parser(sub, reference_setup):
    c = sub.add_parser("calibrate", help="measure the camera: intrinsics, extrinsics (its pose), tone response")
    kinds = c.add_subparsers(dest="calibration", required=True)

    def common(p):
        p.add_argument("--setup", default=reference_setup, help="the set-up the calibration is for")
        p.add_argument("--out", required=True, help="the calibration record to write (JSON)")
        p.add_argument("--write-setup", default=None,
                       help="also write the set-up with this calibration to this path (the --setup path itself "
                            "updates it in place); left untouched if anything fails")

    def board(p):
        p.add_argument("--images", required=True, help="the chessboard images: a glob (quoted) or a list of globs")
        p.add_argument("--board", default="9x6", help="inner corners, COLUMNSxROWS (default 9x6)")
        p.add_argument("--square-mm", type=float, default=25.0, help="the board's square size in mm")
        p.add_argument("--corner-window", type=int, default=0,
                       help="corner refinement half-size in px (0: chosen per view; 11: OpenCV's sample's)")

    i = kinds.add_parser("intrinsics", help="K, distortion and their 1 sigma from chessboard images")
    common(i)
    board(i)
    i.add_argument("--fix-aspect-ratio", action="store_true", help="fy / fx held (square pixels)")
    i.add_argument("--min-views", type=int, default=4, help="views with the board found, at least")
    i.set_defaults(run=cmd_intrinsics)

    e = kinds.add_parser("extrinsics", help="the camera's pose from a board at known stage configurations (hand-eye)")
    common(e)
    board(e)
    e.add_argument("--joints", default=None, help="CSV of stage joint values, one row per image (header: joint names)")
    e.add_argument("--stage-body", default="marker", help="with --joints: the body the board is fixed to")
    e.add_argument("--poses", default=None, help="ViSP pose files (t in m, theta-u in rad), one per image")
    e.add_argument("--mounting", choices=("camera_fixed", "camera_on_hand"), default="camera_fixed",
                   help="camera_fixed: the camera stands, the board rides on the carrier (the SEM's case)")
    e.add_argument("--intrinsics", default=None,
                   help="the camera's intrinsics: a record of `calibrate intrinsics` or a ViSP camera XML "
                        "(default: the set-up's camera)")
    e.add_argument("--refine-intrinsics", action="store_true",
                   help="refine the intrinsics with the pose (the stage's known motions tie the views together); "
                        "with --write-setup both are written")
    e.set_defaults(run=cmd_extrinsics)

    r = kinds.add_parser("response", help="the camera's tone response from frames at known exposures")
    common(r)
    r.add_argument("--frames", required=True, help="frames of a still scene (glob), one per exposure")
    r.add_argument("--exposures", required=True, help="their relative exposures (time or gain), comma-separated")
    r.set_defaults(run=cmd_response)
