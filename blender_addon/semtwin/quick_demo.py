"""`semtwin demo`: the twin doing its job in a few minutes (scripts/demo --precise runs the hour-long
precision protocol instead, paper_experiment.py).

1. The rig: the chamber built from the set-up, saved as chamber.blend; an overview picture.
2. The IR view at home (Cycles), with its passes and K.
3. A captured trajectory: the stage turned by hand (hand-knob speeds, stops) for 3 s at 25 Hz
   (tests/data/live_replay: frames made by the native renderer with other settings than the
   twin's, through the analogue camera model), replayed at its rate into the live engine:
   per-joint errors against the truth while moving and at rest, latency, and a plot of truth
   against mapped (PNG). `--seed N` renders a new one (a few minutes).
4. The paper's experiment: Cycles renders of the chamber at home and after each move (x, y, z
   +0.5 mm, rz and tilt +2 deg), through the camera model, still for FRAMES frames (averaged in
   linear radiance), mapped against native references, the camera registered at home.
"""

import json
import os
import time

import numpy as np

from . import _native, frame_mapping, live, safe_writes, trajectories
from .paper_experiment import PAPER_MOVES

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RECORDING = os.path.join(ROOT, "tests", "data", "live_replay")  # seed 3's trajectory, rendered
RECORDING_SEED = 3
TRAJECTORY_S = 3.0
TRAJECTORY_HZ = 25.0  # the frames are replayed at this rate (a 25 Hz camera: half the reference's)
FRAMES = 64           # still frames averaged per position of the paper's experiment
REGISTER_FRAMES = 10  # the trajectory's frames at home, before its first turn, that register the camera
SCENE_SAMPLES = 8     # Cycles samples of a position's whole frame...
MARKER_SAMPLES = 48   # ...and of its marker's box, pasted in (the mapping looks there)


class Stages:
    """Numbered stage lines with elapsed time: nothing looks hung."""

    def __init__(self, say, total):
        self.say, self.total, self.n, self.t0 = say, total, 0, time.perf_counter()

    def __call__(self, text):
        self.n += 1
        self.say(f"[{self.n}/{self.total} {time.perf_counter() - self.t0:5.0f} s] {text}")

    def note(self, text):
        self.say(f"      {text}")


def run(setup_path, out_dir, seed=0, say=print):
    import bpy

    from .blender import render
    from .blender import rig as rig_module

    os.makedirs(out_dir, exist_ok=True)
    stage = Stages(say, 4)
    stage("building the rig")
    rig = rig_module.build_rig(setup_path)
    setup, kin = rig_module.setup_of(rig)
    blend = os.path.join(out_dir, "chamber.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
    stage.note(f"rig: {blend} ({len(setup.bodies)} bodies, joints {', '.join(kin.joint_names)})")
    overview = render.render_overview(os.path.join(out_dir, "overview.png"), samples=8)
    stage.note(f"overview: {overview['image']} ({overview['seconds']:.0f} s)")

    stage("rendering the IR camera at home (Cycles)")
    home_view = render.render_ir(os.path.join(out_dir, "ir_home.png"), samples=8, passes=("index", "position", "depth"))
    stage.note(f"IR view: {home_view['image']} ({home_view['seconds']:.0f} s); passes and sidecar beside it")
    stage.note("K = " + np.array2string(np.asarray(home_view["K"]), precision=3, suppress_small=True).replace("\n", ""))

    stage(f"a {TRAJECTORY_S:g} s trajectory turned by hand, replayed at {TRAJECTORY_HZ:g} Hz into the live engine")
    trajectory = trajectory_experiment(setup, out_dir, seed, stage.note)

    stage(f"the paper's experiment: Cycles scenes, {FRAMES} still frames a position, native references")
    paper = paper_experiment(rig, setup, kin, out_dir, seed, stage.note)
    safe_writes.replace_atomically(os.path.join(out_dir, "demo.json"),
                                   json.dumps({"seed": seed, "trajectory": trajectory, "paper_experiment": paper}, indent=1))
    say(f"demo finished in {time.perf_counter() - stage.t0:.0f} s; everything is in {out_dir} (demo.json: the tables)")
    return trajectory, paper


def trajectory_experiment(setup, out_dir, seed, note):
    times, truth, moving = trajectories.hand_knob_trajectory(setup, TRAJECTORY_S, TRAJECTORY_HZ,
                                                             seed=RECORDING_SEED + seed)
    frames_dir = RECORDING
    if seed:
        frames_dir = os.path.join(out_dir, "trajectory")
        started = time.perf_counter()
        trajectories.render_frames(setup, truth, frames_dir, seed=RECORDING_SEED + seed, say=lambda t: note(t))
        note(f"{len(truth)} frames rendered in {time.perf_counter() - started:.0f} s (native painter + camera model)")
    else:
        note(f"{len(truth)} frames of {frames_dir} (`--seed N`: another trajectory, rendered first)")
    track_csv = os.path.join(out_dir, "trajectory_track.csv")
    # The stage stands at home before the first turn, as the operator knows: those frames (up to
    # REGISTER_FRAMES) register the camera.
    at_rest = next((i for i, m in enumerate(moving) if m), len(moving))
    register = min(REGISTER_FRAMES, max(0, at_rest - 1))
    results, stats = live.follow(setup.source_path, frames_dir, track_csv, rate=TRAJECTORY_HZ, progress=False,
                                 register_frames=register, say=lambda *a: None)
    if register:
        note(f"first {register} frames at home: {live.registration_line(stats)}")
    names = list(truth[0].keys())
    mapped = {r["frame"]: r for r in results if r["status"] != "lost"}
    rows = {}
    for n in names:
        err = np.array([mapped[i]["joints"][n] - truth[i][n] if i in mapped else np.nan for i in range(len(truth))])
        if n == "stage.rz":
            err = (err + 180.0) % 360.0 - 180.0
        moving_mask = np.array(moving) & np.isfinite(err)
        # At rest: a second after a stop at least, when the filter has settled.
        rest = np.isfinite(err) & ~np.array(moving) & (_time_since_motion(times, moving) >= 1.0)
        rows[n] = {"moving_rms": _rms(err[moving_mask]), "rest_rms": _rms(err[rest]), "all_rms": _rms(err[np.isfinite(err)])}
    unit = {j.name: j.unit for j in setup.joints}
    note(f"{'joint':11s} {'moving RMS':>11s} {'at rest RMS':>12s}")
    for n in names:
        u = "deg" if unit[n] == "deg" else "mm"
        note(f"{n:11s} {rows[n]['moving_rms']:8.3f} {u:3s} {rows[n]['rest_rms']:8.3f} {u}")
    note(f"{stats['mapped']} of {stats['received']} frames mapped, {stats['dropped']} dropped, {stats['lost']} lost; "
         f"latency p50 {stats['latency_p50_ms']:.0f} ms, p99 {stats['latency_p99_ms']:.0f} ms; "
         f"{stats['references']} native references")
    plot = os.path.join(out_dir, "trajectory.png")
    plot_truth_and_mapped(plot, times, truth, mapped, names, unit)
    note(f"plot: {plot}; track: {track_csv}")
    return {"joints": rows, "received": stats["received"], "mapped": stats["mapped"], "dropped": stats["dropped"],
            "lost": stats["lost"], "latency_p50_ms": stats["latency_p50_ms"], "latency_p99_ms": stats["latency_p99_ms"]}


def _time_since_motion(times, moving):
    out, last = [], -1e9
    for t, m in zip(times, moving):
        if m:
            last = t
        out.append(t - last)
    return np.array(out)


def _rms(e):
    return float(np.sqrt(np.mean(np.square(e)))) if len(e) else float("nan")


def plot_truth_and_mapped(path, times, truth, mapped, names, unit):
    """One strip per joint: the truth (grey) and the mapped joints (colour by status), drawn with
    OpenCV (no plotting package needed)."""
    import cv2

    width, strip, left = 900, 120, 110
    img = np.full((strip * len(names) + 30, width, 3), 255, np.uint8)
    t_max = max(times[-1], 1e-9)
    for k, n in enumerate(names):
        top = k * strip + 10
        ys = [truth[i][n] for i in range(len(truth))] + [mapped[i]["joints"][n] for i in mapped]
        if n == "stage.rz":
            ys = [(y + 180.0) % 360.0 - 180.0 for y in ys]
        lo, hi = min(ys), max(ys)
        pad = max(1e-3, 0.1 * (hi - lo))
        lo, hi = lo - pad, hi + pad

        def xy(t, v):
            if n == "stage.rz":
                v = (v + 180.0) % 360.0 - 180.0
            return (int(left + (width - left - 10) * t / t_max), int(top + (strip - 20) * (hi - v) / (hi - lo)))

        cv2.rectangle(img, (left, top), (width - 10, top + strip - 20), (200, 200, 200), 1)
        cv2.putText(img, f"{n} ({'deg' if unit[n] == 'deg' else 'mm'})", (4, top + 40), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, f"{hi:.2f}", (4, top + 10), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (90, 90, 90), 1, cv2.LINE_AA)
        cv2.putText(img, f"{lo:.2f}", (4, top + strip - 22), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (90, 90, 90), 1, cv2.LINE_AA)
        pts = np.array([xy(times[i], truth[i][n]) for i in range(len(truth))], np.int32)
        cv2.polylines(img, [pts], False, (150, 150, 150), 2, cv2.LINE_AA)
        for i, r in mapped.items():
            colour = (40, 160, 40) if r["status"] == "tracked" else (0, 140, 255)
            cv2.circle(img, xy(times[i], r["joints"][n]), 2, colour, -1, cv2.LINE_AA)
    cv2.putText(img, "grey: truth   dots: mapped (green tracked, orange low confidence)   time 0-%.1f s" % t_max,
                (left, img.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.imwrite(path, img)


def captured_still(rig, joints, out_dir, name, seed):
    """A position's linear radiance by Cycles (the whole frame at SCENE_SAMPLES, the marker's box
    again at MARKER_SAMPLES, pasted in): the chamber as the real camera would see it."""
    import cv2

    from .blender import render
    from .blender import rig as rig_module
    from .conventions import grey_from_colour

    rig_module.set_joints(rig, joints, limit_motion=False)
    setup, kin = rig_module.setup_of(rig)
    path = os.path.join(out_dir, f"captured_{name}_radiance.exr")
    render.render_ir(path, samples=SCENE_SAMPLES, seed=seed)
    frame = grey_from_colour(cv2.imread(path, cv2.IMREAD_UNCHANGED), "BGR")
    box = frame_mapping.marker_pixel_box(setup, rig_module.joint_values(rig))
    box_path = path.replace(".exr", "_marker.exr")
    render.render_ir(box_path, samples=MARKER_SAMPLES, seed=seed + 1, region=box)
    x0, y0, x1, y1 = box
    frame[y0:y1, x0:x1] = grey_from_colour(cv2.imread(box_path, cv2.IMREAD_UNCHANGED), "BGR")[y0:y1, x0:x1]
    return frame.astype(np.float32)


def paper_experiment(rig, setup, kin, out_dir, seed, note):
    import cv2

    from .blender import rig as rig_module
    from .registration import CameraRegistration

    home = kin.home()
    renderer = _native.IrRenderer(setup, threads=os.cpu_count() or 1)

    def measure(joints, name, k):
        started = time.perf_counter()
        linear = captured_still(rig, joints, out_dir, name, seed=1000 * seed + 10 * k)
        averager = _native.StaticFrameAverage(max_frames=FRAMES, setup=setup)
        for i in range(FRAMES):
            frame = _native.simulate_ir_capture(linear, seed=seed * 100000 + 1000 * k + i)
            if i == 0:
                cv2.imwrite(os.path.join(out_dir, f"captured_{name}.png"), frame)
            averaged = averager.push(frame)
        # The twin's reference at the estimate: one pass against home's, then one at the estimate.
        q = home
        for _ in range(2):
            image, mask, _ = renderer.render(q)
            threshold = _native.SMALL_MARKER_HESSIAN_THRESHOLD
            reference = _native.build_reference_map(setup, image, mask, q, threshold)
            mapper = _native.FrameMapper(setup, reference, q, hessian_threshold=threshold)
            result = mapper.process(averaged)
            if result["status"] == "lost":
                break
            q = kin.validate(result["joints"])
        note(f"{name}: {result['status']} ({time.perf_counter() - started:.0f} s)")
        return result

    before = measure(home, "home", 0)
    if before["status"] == "lost":
        note(f"home frame lost: {before['message']}")
        return []
    registration = CameraRegistration.at_known_configuration(kin, home, before["camera_from_marker"])
    registered_home = registration.joints(before["camera_from_marker"], seed=before["joints"])
    true_home = kin.chamber_from_frame("marker", home)[:3, 3]
    rows = []
    for k, (label, change) in enumerate(PAPER_MOVES, start=1):
        truth = kin.validate(change)
        after = measure(truth, label.split()[0].replace(".", "_"), k)
        rig_module.set_joints(rig, home, limit_motion=False)
        if after["status"] == "lost":
            rows.append({"move": label, "status": "lost", "message": after["message"]})
            continue
        joints_after = registration.joints(after["camera_from_marker"], seed=after["joints"])
        measured = kin.chamber_from_frame("marker", joints_after)[:3, 3] - kin.chamber_from_frame("marker", registered_home)[:3, 3]
        true_move = kin.chamber_from_frame("marker", truth)[:3, 3] - true_home
        rows.append({"move": label, "status": after["status"], "error_um": float(np.linalg.norm(measured - true_move) * 1000),
                     "reprojection_px": after["reprojection_px"]})
    note(f"{'move':18s} {'error':>9s} {'reproj.':>8s}  status")
    for r in rows:
        if r["status"] == "lost":
            note(f"{r['move']:18s} lost: {r['message']}")
        else:
            note(f"{r['move']:18s} {r['error_um']:6.1f} um {r['reprojection_px']:6.3f}px  {r['status']}")
    note("(the measured marker displacement against the true one, camera registered at home; the paper: "
         "100 um off for 0.5 mm, 11.6 px; scripts/demo --precise: the hour-long protocol, a few um)")
    return rows
