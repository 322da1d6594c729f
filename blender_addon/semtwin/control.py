"""Control from Python: the operator's set-points driven onto the stage by the closed-loop
controller (semtwin._native.Station: C++), read from a targets.csv and reported in control.csv.
No bpy here: `semtwin control`, scripts/bench_control.py and the add-on's Control panel use it.

    station = open_station("scenes/hitachi_s4500_motorised.json", plant="sim:3", log_path="control.log")
    result = station.go_to({"stage.x": 13.0})          # {'status', 'reason', 'measured', 'truth', ...}
"""

import csv
import math
import os
import threading

from . import _native, safe_writes

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MOTORISED_SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500_motorised.json")
STATUSES = ("reached", "refused", "stopped", "timeout")


def open_station(setup_path, plant="sim", start=None, camera="", log_path="", **options):
    """A Station on a set-up file; options are Station's (tolerance_mm, settle_frames, ...)."""
    setup = _native.load_setup(setup_path)
    return _native.Station(setup, plant=plant, start=start, camera=camera, log_path=log_path or "", **options)


def actuated_joints(station):
    return list(station.closed_loop_joints) + list(station.open_loop_joints)


def read_targets(path, joints):
    """One {joint: value} per row of a CSV whose columns are joint names (empty cells: not set).
    ValueError names the file, the row and column for anything unusable."""
    if not os.path.isfile(path):
        raise ValueError(f"--targets {path}: no such file")
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if not reader.fieldnames:
            raise ValueError(f"{path}: empty file (expected a header of joint names, e.g. stage.x,stage.y)")
        unknown = [c for c in reader.fieldnames if c.strip() not in joints]
        if unknown:
            raise ValueError(f"{path}: column {unknown[0]!r} is not an actuated joint (expected some of: "
                             f"{', '.join(joints)})")
        for n, row in enumerate(reader, start=2):
            values = {}
            for column, text in row.items():
                if column is None:
                    raise ValueError(f"{path}: line {n} has more cells than the header")
                text = (text or "").strip()
                if not text:
                    continue
                try:
                    value = float(text)
                except ValueError:
                    raise ValueError(f"{path}: line {n}, column {column.strip()!r}: {text!r} is not a number") from None
                if not math.isfinite(value):
                    raise ValueError(f"{path}: line {n}, column {column.strip()!r}: {text!r} is not finite")
                values[column.strip()] = value
            if not values:
                raise ValueError(f"{path}: line {n} sets no joint")
            rows.append(values)
    if not rows:
        raise ValueError(f"{path}: no set-points (a header and one row per set-point)")
    return rows


def csv_columns(joints):
    return (["row"] + [f"setpoint.{j}" for j in joints] + ["status", "reason"] + list(joints)
            + [f"true.{j}" for j in joints] + [f"open_loop.{j}" for j in joints]
            + ["steps", "frames", "moves", "time_s", "open_loop_steps", "blocked_by"])


def csv_row(index, result, joints):
    def cells(values):
        return [("" if values is None else f"{values[j]:.6f}") for j in joints]

    blocked = result["blocked"]
    return ([index] + cells(result["setpoint"]) + [result["status"], result["reason"]] + cells(result["measured"])
            + cells(result["truth"]) + cells(result["open_loop"])
            + [result["steps"], result["frames"], result["moves"], f"{result['time_s']:.3f}", result["open_loop_steps"],
               "" if blocked is None else f"{blocked[0]}-{blocked[1]}"])


def run_control(setup_path, plant, targets_path, out_path, log_path=None, say=print, **options):
    """Every row of targets.csv as a set-point, in order; control.csv written row by row. Returns
    the results (dicts as Station.go_to gives them)."""
    if not (plant == "sim" or plant.startswith(("sim:", "tcp:", "serial:"))):
        raise ValueError(f"--plant {plant!r}: expected sim, sim:SEED, tcp:HOST:PORT or serial:PATH[:BAUD]")
    out_path = os.path.abspath(out_path)
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    log_path = log_path or os.path.splitext(out_path)[0] + ".log"
    setup = _native.load_setup(setup_path)
    if not setup.actuators:
        raise ValueError(f"--setup {setup_path}: the set-up declares no actuators (nothing is motorised; "
                         f"e.g. scenes/hitachi_s4500_motorised.json)")
    targets = read_targets(targets_path, [a.joint for a in setup.actuators])  # refused before anything moves
    station = open_station(setup_path, plant=plant, log_path=log_path, **options)
    joints = actuated_joints(station)
    say(f"control: {len(targets)} set-points on {plant}; closed loop on {', '.join(station.closed_loop_joints)}; "
        f"log {log_path}")
    results = []
    # Row by row into control.csv.partial, published as control.csv however the run ends.
    with safe_writes.CsvRows(out_path, csv_columns(joints)) as rows:
        for i, values in enumerate(targets):
            r, interrupt = go_to_stoppably(station, values)
            results.append(r)
            rows.writerow(csv_row(i, r, joints))
            say(f"  {i}: {r['status']}" + (f" ({r['reason']})" if r["reason"] else "")
                + f", {r['steps']} steps, {r['frames']} frames")
            if interrupt:
                say("control: interrupted: emergency stop engaged; the set-points so far are in control.csv")
                raise interrupt
    say(f"control.csv: {out_path}")
    return results


def go_to_stoppably(station, values):
    """station.go_to(values) on a worker thread, this (the main) thread waiting on it, so that a
    KeyboardInterrupt (Ctrl-C, or SIGTERM through safe_writes.raise_on_termination) reaches it at
    once: the motion is stopped by the emergency stop within a frame, not after the set-point.
    Returns (the result, the interrupt or None)."""
    done, finished = {}, threading.Event()

    def move():
        try:
            done["result"] = station.go_to(values)
        except BaseException as error:  # handed to the main thread as it is
            done["error"] = error
        finally:
            finished.set()

    worker = threading.Thread(target=move, name="semtwin-go-to", daemon=True)
    worker.start()
    interrupt = None
    # An Event, not Thread.join(timeout): a join the interrupt breaks into can leave is_alive() False early.
    while not finished.is_set():
        try:
            finished.wait(0.05)
        except KeyboardInterrupt as pressed:
            interrupt = interrupt or pressed
            station.emergency_stop()
    worker.join()
    if "error" in done:
        raise done["error"]
    return done["result"], interrupt


def joint_error(setup, name, value):
    """A joint error in its units, full turns folded for a joint that wraps (stage.rz)."""
    wraps = any(j.name == name and j.wraps for j in setup.joints)
    return (value + 180.0) % 360.0 - 180.0 if wraps else value
