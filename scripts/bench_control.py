#!/usr/bin/python3
"""Control's benchmark on the simulated plant: random set-points around the reference
set-up's home, each reachable from home and from the previous one without collision, driven in
turn by the closed-loop controller (the camera, through the mapping stack, closing the loop) and,
on an identical plant, by dead reckoning (counted steps). Prints, per set-point, the true error of
both and the camera frames the loop took to settle, then a summary; writes control.csv, the
controller's log and bench_control.json to --out.

    /usr/bin/python3 scripts/bench_control.py [--count 50] [--seed 0] [--plant-seed 1] [--settle-frames 32]

Each frame is a native render of the plant's truth through the camera model; a set-point costs
tens of seconds on 2 cores. Rows are written as they come: an interrupted run keeps its rows."""

import argparse
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import numpy as np  # noqa: E402

from semtwin import _native, control  # noqa: E402
from semtwin.camera_family import describe, draw_camera  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500_motorised.json")
STAGE = ("stage.x", "stage.y", "stage.z", "stage.tilt", "stage.rz")
# Around home: +-1 mm on x, y, z; tilt -2..4 deg; rotation +-4 deg.
RANGES = {"stage.x": (-1.0, 1.0), "stage.y": (-1.0, 1.0), "stage.z": (-1.0, 1.0), "stage.tilt": (-2.0, 4.0),
          "stage.rz": (-4.0, 4.0)}


def random_setpoints(setup, count, seed, clearance_mm):
    kin = _native.KinematicTree(setup)
    world = _native.CollisionWorld(setup)
    home = kin.home()
    rng = np.random.default_rng(seed)
    out, previous, tried = [], home, 0
    while len(out) < count:
        tried += 1
        values = {j: home[j] + rng.uniform(*RANGES[j]) for j in STAGE}
        values["stage.rz"] %= 360.0
        q = kin.validate(values, base=home)
        if world.colliding_pairs(q):
            continue
        if not all(world.limit_motion(q, start=s, clearance_mm=clearance_mm).reached for s in (home, previous)):
            continue
        sp = {j: q[j] for j in STAGE}
        out.append(sp)
        previous = q
    return out, tried


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--count", type=int, default=50)
    p.add_argument("--seed", type=int, default=0, help="the set-points")
    p.add_argument("--plant-seed", type=int, default=1, help="the simulated plant (sim:SEED)")
    p.add_argument("--settle-frames", type=int, default=32)
    p.add_argument("--tolerance-mm", type=float, default=0.004)
    p.add_argument("--tolerance-deg", type=float, default=0.02)
    p.add_argument("--speed-scale", type=float, default=2.0,
                   help="every drive's steps per second times this (2: x, y 4 mm/s, z 2 mm/s, tilt 10 deg/s, "
                        "rotation 20 deg/s): fewer frames, each a render, per move")
    p.add_argument("--depth-bias-sigma-mm", type=float, default=None,
                   help="the mapping's depth bias the loop weighs its steps against (default: the controller's)")
    p.add_argument("--camera-seed", type=int, default=None,
                   help="the simulated camera drawn from the camera family the set-up does not describe "
                        "(semtwin/camera_family.py) with this seed (default: the simulated camera's own model)")
    p.add_argument("--out", default=os.path.join(ROOT, "out", "bench_control"))
    p.add_argument("--summarise", metavar="CONTROL_CSV", default=None,
                   help="only print the table and summary of an earlier (perhaps interrupted) run's control.csv")
    args = p.parse_args()
    if args.summarise:
        summarise_csv(args.summarise)
        return
    os.makedirs(args.out, exist_ok=True)
    setup = _native.load_setup(SETUP)
    world = _native.CollisionWorld(setup)
    setpoints, tried = random_setpoints(setup, args.count, args.seed, 0.05)
    print(f"{len(setpoints)} set-points ({tried} drawn, the others collide or are not reachable without collision)",
          flush=True)
    camera = None
    if args.camera_seed is not None:
        camera = draw_camera(np.random.default_rng(args.camera_seed))
        camera["seed"] = args.camera_seed * 7919 + 1  # its temporal noise
        print(f"camera {args.camera_seed} of the family: {describe(camera)}", flush=True)
    started = time.perf_counter()
    station = control.open_station(SETUP, plant=f"sim:{args.plant_seed}", log_path=os.path.join(args.out, "control.log"),
                                   settle_frames=args.settle_frames, register_frames=max(16, args.settle_frames),
                                   tolerance_mm=args.tolerance_mm, tolerance_deg=args.tolerance_deg,
                                   speed_scale=args.speed_scale, camera_model=camera,
                                   **({} if args.depth_bias_sigma_mm is None else
                                      {"depth_bias_sigma_mm": args.depth_bias_sigma_mm}))
    print(f"station made (first reference, camera registered at home) in {time.perf_counter() - started:.0f} s", flush=True)
    joints = control.actuated_joints(station)
    rows = []
    header = (f"{'#':>3} {'status':8} {'frames':>6} {'steps':>6} | closed loop: {'x':>6} {'y':>6} {'z':>6} um "
              f"{'tilt':>6} {'rz':>6} deg | dead reckoning: {'x':>6} {'y':>6} {'z':>6} um {'tilt':>6} {'rz':>6} deg")
    print(header, flush=True)
    csv_path = os.path.join(args.out, "control.csv")
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        import csv

        w = csv.writer(f)
        w.writerow(control.csv_columns(joints) + ["wall_s"])
        for i, sp in enumerate(setpoints):
            t = time.perf_counter()
            r = station.go_to(sp)
            wall = time.perf_counter() - t
            w.writerow(control.csv_row(i, r, joints) + [f"{wall:.1f}"])
            f.flush()
            closed = {j: control.joint_error(setup, j, r["truth"][j] - sp[j]) for j in STAGE}
            opened = {j: control.joint_error(setup, j, r["open_loop"][j] - sp[j]) for j in STAGE}
            collided = [f"{c.body_a}-{c.body_b}" for c in world.colliding_pairs(r["truth"])]
            rows.append({"setpoint": sp, "status": r["status"], "reason": r["reason"], "frames": r["frames"],
                         "steps": r["steps"], "moves": r["moves"], "wall_s": wall, "closed": closed, "open": opened,
                         "collisions": collided, "open_loop_steps": r["open_loop_steps"]})

            def um(e):
                return " ".join(f"{e[j] * 1000:+6.1f}" for j in STAGE[:3]) + " um " + \
                       " ".join(f"{e[j]:+6.3f}" for j in STAGE[3:]) + " deg"

            print(f"{i:3d} {r['status']:8} {r['frames']:6d} {r['steps']:6d} | closed loop: {um(closed)} | "
                  f"dead reckoning: {um(opened)}" + (f"  ({r['reason']})" if r["status"] != "reached" else "")
                  + (f"  COLLISION {collided}" if collided else ""), flush=True)
    summary = summarise(rows)
    summary["wall_s_total"] = time.perf_counter() - started
    with open(os.path.join(args.out, "bench_control.json"), "w", encoding="utf-8") as f:
        json.dump({"args": vars(args), "camera_model": camera, "summary": summary, "rows": rows}, f, indent=1)
    print_summary(summary)


def summarise_csv(path):
    import csv

    setup = _native.load_setup(SETUP)
    world = _native.CollisionWorld(setup)
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for c in csv.DictReader(f):
            sp = {j: float(c[f"setpoint.{j}"]) for j in STAGE}
            truth = {j: float(c[f"true.{j}"]) for j in STAGE}
            opened = {j: float(c[f"open_loop.{j}"]) for j in STAGE}
            full_truth = {k[5:]: float(v) for k, v in c.items() if k.startswith("true.") and v}
            rows.append({"status": c["status"], "reason": c["reason"], "frames": int(c["frames"]),
                         "steps": int(c["steps"]), "wall_s": float(c.get("wall_s") or 0),
                         "closed": {j: control.joint_error(setup, j, truth[j] - sp[j]) for j in STAGE},
                         "open": {j: control.joint_error(setup, j, opened[j] - sp[j]) for j in STAGE},
                         "collisions": [f"{p.body_a}-{p.body_b}" for p in world.colliding_pairs(full_truth)]})
    print("| # | status | frames | closed loop x, y, z (µm) | tilt, rz (°) | dead reckoning x, y, z (µm) | tilt, rz (°) |")
    print("|---|---|---|---|---|---|---|")
    for i, r in enumerate(rows):
        def cells(e):
            return (", ".join(f"{e[j] * 1000:+.1f}" for j in STAGE[:3]) + " | " +
                    ", ".join(f"{e[j]:+.3f}" for j in STAGE[3:]))
        print(f"| {i} | {r['status']} | {r['frames']} | {cells(r['closed'])} | {cells(r['open'])} |")
    print_summary(summarise(rows))


def summarise(rows):
    s = {"set_points": len(rows), "status": {}}
    for r in rows:
        s["status"][r["status"]] = s["status"].get(r["status"], 0) + 1
    for kind in ("closed", "open"):
        e = np.array([[r[kind][j] for j in STAGE] for r in rows])
        lin = np.abs(e[:, :3]).max(axis=1) * 1000
        ang = np.abs(e[:, 3:]).max(axis=1)
        s[kind] = {"max_um": float(lin.max()), "median_um": float(np.median(lin)),
                   "rms_um": {j: float(np.sqrt(np.mean(e[:, k] ** 2)) * 1000) for k, j in enumerate(STAGE[:3])},
                   "max_deg": float(ang.max()), "median_deg": float(np.median(ang)),
                   "rms_deg": {j: float(np.sqrt(np.mean(e[:, 3 + k] ** 2))) for k, j in enumerate(STAGE[3:])},
                   "within_10um_0.2deg": int(np.sum((lin <= 10) & (ang <= 0.2)))}
    frames = np.array([r["frames"] for r in rows])
    s["frames"] = {"median": float(np.median(frames)), "max": int(frames.max()), "min": int(frames.min())}
    s["collisions"] = sum(1 for r in rows if r["collisions"])
    s["wall_s_median"] = float(np.median([r["wall_s"] for r in rows]))
    return s


def print_summary(s):
    print(f"\n{s['set_points']} set-points: " + ", ".join(f"{n} {k}" for k, n in s["status"].items())
          + f"; {s['collisions']} ending in collision")
    print(f"{'':16} {'worst x/y/z':>12} {'median':>8} {'RMS x, y, z':>22} {'worst tilt/rz':>14} {'median':>8} "
          f"{'within 10 um, 0.2 deg':>22}")
    for kind, name in (("closed", "camera loop"), ("open", "dead reckoning")):
        k = s[kind]
        rms = ", ".join(f"{v:.1f}" for v in k["rms_um"].values())
        print(f"{name:16} {k['max_um']:9.1f} um {k['median_um']:5.1f} um {rms:>19} um {k['max_deg']:10.3f} deg "
              f"{k['median_deg']:5.3f} deg {k['within_10um_0.2deg']:>10d} of {s['set_points']}")
    f = s["frames"]
    print(f"camera frames to settle: median {f['median']:.0f}, min {f['min']}, max {f['max']} "
          f"(50 Hz: {f['median'] / 50:.1f} s); wall time a set-point, median {s['wall_s_median']:.0f} s")


if __name__ == "__main__":
    main()
