"""Captured trajectories with their truth, without Blender: stage moves as an operator makes them
by hand (knob turns at up to 0.5 mm/s and 2 deg/s, one or two joints at a time, with stops),
rendered by the twin's native renderer with other settings than its references and passed
through the analogue camera model, so that a camera that differs from the twin is what is
mapped. For the live replay benchmark, the UI test and the demo."""

import csv
import os

import cv2
import numpy as np

from . import _native, conventions, safe_writes

# Hand-knob speeds (per second) and how long a turn lasts.
KNOB_SPEED = {"mm": 0.5, "deg": 2.0}
TURN_S = (0.6, 2.0)
STOP_S = (0.4, 1.2)
# How far from home the operator goes (a marker that stays in view).
REACH = {"stage.x": 1.0, "stage.y": 1.0, "stage.z": 1.0, "stage.rz": 6.0, "stage.tilt": 4.0}


def hand_knob_trajectory(setup, seconds, rate_hz, seed=0, start=None):
    """Configurations ({joint: value} of the joints that carry the marker) at rate_hz for `seconds`:
    turns of one or two knobs at a time, with smooth starts and stops (a quarter of a second), and
    pauses between them. Returns (times_s, configurations, moving) where moving[i] says whether a
    knob was turning at frame i."""
    kin = _native.KinematicTree(setup)
    names = kin.joints_moving("marker")
    units = {j.name: j.unit for j in setup.joints}
    rng = np.random.default_rng(seed)
    home = kin.home()
    q = {n: float((start or home)[n]) for n in names}
    plan = []  # (t0, t1, {joint: velocity})
    t = 0.5
    while t < seconds:
        turn = rng.uniform(*TURN_S)
        joints = rng.choice(names, size=int(rng.integers(1, 3)), replace=False)
        velocity = {}
        for j in joints:
            speed = KNOB_SPEED["deg" if units[j] == "deg" else "mm"] * rng.uniform(0.4, 1.0)
            # Turn back towards home when far out.
            offset = q[j] - home[j]
            sign = -np.sign(offset) if abs(offset) > 0.5 * REACH.get(j, 1.0) else rng.choice([-1.0, 1.0])
            velocity[j] = sign * speed
            q[j] += velocity[j] * turn
        plan.append((t, t + turn, velocity))
        t += turn + rng.uniform(*STOP_S)
    times = np.arange(int(seconds * rate_hz)) / rate_hz
    configs, moving = [], []
    for ti in times:
        c = {n: float((start or home)[n]) for n in names}
        turning = False
        for t0, t1, vel in plan:
            ramp = 0.25
            if ti <= t0:
                continue
            # Distance covered: a velocity profile with quarter-second ramps at both ends.
            duration = t1 - t0
            done = min(ti, t1) - t0
            full = _ramped_distance(done, duration, ramp)
            for j, v in vel.items():
                c[j] += v * full
            turning = turning or t0 < ti < t1
        configs.append(kin.validate(dict(home, **c)))
        moving.append(turning)
    return times, [{n: cfg[n] for n in names} for cfg in configs], moving


def _ramped_distance(t, duration, ramp):
    """Distance at time t of a unit-velocity move of `duration` with linear ramps of `ramp` s at
    both ends (scaled so the full move covers `duration` units, as a constant velocity would)."""
    ramp = min(ramp, duration / 2)
    total = duration - ramp  # area under the trapezoid of unit height
    scale = duration / total
    if t <= ramp:
        d = 0.5 * t * t / ramp
    elif t <= duration - ramp:
        d = 0.5 * ramp + (t - ramp)
    else:
        r = duration - t
        d = total - 0.5 * r * r / ramp
    return d * scale


# The painter: the twin's renderer with other settings than its references (coarser grid, fewer
# light and bounce samples, a wider box, so the background shows), then the camera model.
PAINTER = dict(pixel_samples=3, light_samples=2, bounce_samples=2, threads=2)
# A painter whose own noise stays below the camera's. The coarse one freezes its sampling noise
# into each render: frames of one pose share it, so a stage at rest is mapped with a bias that
# changes from one stop to the next (measured, bench_live seed 3: the mean depth of 16 frames at
# each of its five stops, against a reference at the truth, spread over -89..-195 um with PAINTER,
# -98..-145 um with this one, the frames' own scatter giving +-15 um). A real camera has no such
# noise. About 3 times PAINTER's cost a render.
FINE_PAINTER = dict(pixel_samples=4, light_samples=4, bounce_samples=4, bounce_rotation=True, threads=2)
PAINTERS = {"coarse": PAINTER, "fine": FINE_PAINTER}
CAMERA = dict(blur_sigma_px=0.7, vignetting=0.2, black_level=0.02, shot_noise=0.004, read_noise=0.008,
              line_jitter_px=0.15, gamma=1 / 2.2)


def render_frames(setup, configurations, out_dir, seed=0, camera=None, margin_px=90, say=None, painter="coarse"):
    """Writes frame_NNNN.png (8-bit, the camera model on, its own noise per frame) for each
    configuration and truth.csv; returns the frame paths. painter: a name of PAINTERS or the
    IrRenderer's options. A configuration equal to the one before reuses its render (the renderer
    is deterministic); each frame still has its own camera noise."""
    os.makedirs(out_dir, exist_ok=True)
    if isinstance(painter, str) and painter not in PAINTERS:
        raise ValueError(f"painter {painter!r}: expected one of {', '.join(sorted(PAINTERS))} or IrRenderer options")
    options = PAINTERS[painter] if isinstance(painter, str) else painter
    painter = _native.IrRenderer(setup, **options)
    model = dict(CAMERA, **(camera or {}))
    paths = []
    previous, linear = None, None
    for i, c in enumerate(configurations):
        if c != previous:
            image, _, box = painter.render(c, region=_grown_box(painter, c, margin_px, setup))
            linear = conventions.linear_from_srgb(image)
            previous = dict(c)
        frame = _native.simulate_ir_capture(linear, seed=seed * 100000 + i + 1, **model)
        path = os.path.join(out_dir, f"frame_{i:04d}.png")
        cv2.imwrite(path, frame)
        paths.append(path)
        if say and (i + 1) % 25 == 0:
            say(f"rendered {i + 1}/{len(configurations)} frames")
    names = list(configurations[0].keys()) if configurations else []
    rows = [["frame", *names]] + [[i, *(f"{c[n]:.6f}" for n in names)] for i, c in enumerate(configurations)]
    safe_writes.replace_atomically(os.path.join(out_dir, "truth.csv"), safe_writes.csv_text(rows))
    return paths


def _grown_box(painter, joints, margin_px, setup):
    box = painter.marker_box(joints, margin_px)
    if box is None:
        raise ValueError("the marker is not in front of the camera at " + str(joints))
    return box


def read_truth(path):
    """truth.csv as (frame numbers, {joint: array})."""
    with open(path, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    names = [k for k in rows[0] if k != "frame"]
    return np.array([int(r["frame"]) for r in rows]), {n: np.array([float(r[n]) for r in rows]) for n in names}
