#!/usr/bin/python3
"""Where a control run's error lies along the camera's line of sight: from a control.csv of
`semtwin control` or scripts/bench_control.py, per block of set-points, the mean of the closed
loop's estimate minus the truth and of the truth minus the set-point, both projected on the
translations' line of sight g (the stage joints' change that moves the marker 1 mm deeper in the
camera, from the kinematics at home). With --plant-seed, also the simulated plant's drift along g
(the plant left standing 100 s) and what it would leave unseen by each block's mid-time.

    /usr/bin/python3 scripts/control_along_sight.py out/bench_control/control.csv [--plant-seed 2] [--block 10]"""

import argparse
import csv
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import numpy as np  # noqa: E402

from semtwin import _native  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500_motorised.json")
TRANSLATIONS = ("stage.x", "stage.y", "stage.z")


def line_of_sight(kin, q, step_mm=1e-3):
    """The translations' change (a unit vector) that moves the marker along the camera's z."""
    def marker_in_camera(values):
        t = np.linalg.inv(kin.chamber_from_camera(values)) @ kin.chamber_from_frame("marker", values)
        return t[:3, 3]

    base = marker_in_camera(q)
    jac = np.column_stack([(marker_in_camera(dict(q, **{j: q[j] + step_mm})) - base) / step_mm for j in TRANSLATIONS])
    g = np.linalg.solve(jac, np.array([0.0, 0.0, 1.0]))
    return g / np.linalg.norm(g)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("control_csv")
    p.add_argument("--plant-seed", type=int, default=None)
    p.add_argument("--block", type=int, default=10)
    p.add_argument("--setup", default=SETUP)
    p.add_argument("--log", default=None, help="the run's control.log: the camera's stills against the truth")
    args = p.parse_args()
    setup = _native.load_setup(args.setup)
    kin = _native.KinematicTree(setup)
    g = line_of_sight(kin, kin.home())
    try:
        with open(args.control_csv, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        estimate = np.array([[float(r[j]) - float(r["true." + j]) for j in TRANSLATIONS] for r in rows]) * 1000 @ g
        error = np.array([[float(r["true." + j]) - float(r["setpoint." + j]) for j in TRANSLATIONS] for r in rows]) * 1000 @ g
        elapsed = np.cumsum([float(r["time_s"]) for r in rows])
    except (OSError, KeyError, ValueError) as e:
        raise SystemExit(f"{args.control_csv}: not a control.csv with measured, true and set-point joints ({e})")
    blocks = range(0, len(rows), args.block)
    print(f"{len(rows)} set-points; line of sight g over x, y, z: {' '.join(f'{v:+.3f}' for v in g)}")
    print("estimate - truth along g, per block (um):", " ".join(f"{estimate[k:k + args.block].mean():+.1f}" for k in blocks))
    print("truth - set-point along g, per block (um):", " ".join(f"{error[k:k + args.block].mean():+.1f}" for k in blocks))
    if args.plant_seed is not None:
        plant = _native.SimulatedPlant(setup, seed=args.plant_seed)
        before = plant.truth
        plant.wait(100.0)
        drift = np.array([(plant.truth[j] - before[j]) / 100.0 * 1000 for j in TRANSLATIONS]) @ g
        print(f"plant sim:{args.plant_seed} drifts {drift:+.3f} um/s along g; unseen by each block's mid-time (um):",
              " ".join(f"{-drift * elapsed[k:k + args.block].mean():+.1f}" for k in blocks))

    if args.log:
        stills_against_truth(args.log, rows, g, args.block)


def last_stills(log_path):
    """Each set-point's last still measurement ({joint: value}) from a control.log, in order."""
    stills, last = [], None
    with open(log_path, encoding="utf-8") as f:
        for line in f:
            fields = line.rstrip("\n").split("\t")
            if len(fields) < 5:
                continue
            if fields[2] == "measure" and "=" in fields[4]:
                last = {k: float(v) for k, v in re.findall(r"(\S+)=(-?[\d.]+)", fields[4])}
            elif fields[2] == "result":
                stills.append(last)
    return stills


def stills_against_truth(log_path, rows, g, block):
    try:
        stills = last_stills(log_path)
    except OSError as e:
        raise SystemExit(f"{log_path}: {e}")
    pairs = [(s, r) for s, r in zip(stills, rows) if s and all(j in s for j in TRANSLATIONS)]
    if not pairs:
        raise SystemExit(f"{log_path}: no still measurements with the stage's translations")
    d = np.array([[s[j] - float(r["true." + j]) for j in TRANSLATIONS] for s, r in pairs]) * 1000
    along = d @ g
    across = np.linalg.norm(d - np.outer(along, g), axis=1)
    print(f"the camera's last still of each of {len(pairs)} set-points minus its final truth: along g per block (um):",
          " ".join(f"{along[k:k + block].mean():+.0f}" for k in range(0, len(pairs), block)),
          f"(sd {along.std():.0f}); across g: median {np.median(across):.1f} um, RMS {np.sqrt(np.mean(across ** 2)):.1f} um")


if __name__ == "__main__":
    main()
