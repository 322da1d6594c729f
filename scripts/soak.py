#!/usr/bin/python3
"""The soak: a shift's worth of frames, good and bad, through the live engine and the batch
command, watching memory, descriptors and threads and accounting for every frame.

    /usr/bin/python3 scripts/soak.py [--frames 10000] [--bad-every 10] [--part engine|batch|both]
                                     [--segment 0:18] [--out out/soak]

A segment of the replayed sequence (tests/data/live_replay; by default its first 18 frames, the
stage at rest at home with the camera's own noise: looping the whole 75-frame move renders a new
reference every few frames, about 2 s each on the shared 2 cores, an hour for 10 000 frames;
--segment 0:75 for that) loops; every --bad-every-th frame is a
bad one, in turn: black, noise, truncated (the top third of a frame), wrong size, marker covered,
NaN (float) and wrong dtype (int64). The engine part pushes them in memory (semtwin.LiveEngine,
lossless); NaN and int64 frames must be refused at push() with ValueError, every other frame must
come back as exactly one result. The batch part writes one folder of --frames files (the good
ones and black / noise / wrong-size / covered frames as symlinks, plus truncated, empty, not-an-
image and NaN EXR files) and runs `scripts/semtwin map` on it in headless Blender: track.csv
must have one row per file. Both sample resident memory (VmRSS), open descriptors and threads of
the process doing the work; figures go to <out>/soak.json and docs/reliability.md."""

import argparse
import csv
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

import semtwin  # noqa: E402
from semtwin import safe_writes  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
REPLAY = os.path.join(ROOT, "tests", "data", "live_replay")
RATE_HZ = 25.0  # the replay's own rate: the frames' times on the recording's clock
BAD_KINDS = ("black", "noise", "truncated", "wrong_size", "covered", "nan", "int64")
# Kinds the engine must refuse at the door (the caller hears why at once) rather than map as lost.
REFUSED_AT_PUSH = ("nan", "int64")


def process_figures(pid="self"):
    """(resident MB, open descriptors, threads) of a process, from /proc."""
    rss_kb = threads = 0
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                rss_kb = int(line.split()[1])
            elif line.startswith("Threads:"):
                threads = int(line.split()[1])
    return rss_kb / 1024.0, len(os.listdir(f"/proc/{pid}/fd")), threads


def replay_frames(segment):
    first, last = segment
    names = sorted(n for n in os.listdir(REPLAY) if n.endswith(".png"))[first:last]
    frames = [cv2.imread(os.path.join(REPLAY, n), cv2.IMREAD_UNCHANGED) for n in names]
    truth = list(csv.DictReader(open(os.path.join(REPLAY, "truth.csv"))))
    start = {k: float(v) for k, v in truth[first].items() if k != "frame"}
    return names, frames, start


def marker_box(setup, frame, start):
    """The marker's bounding box (x0, y0, x1, y1) in a good frame, from the engine's own outline."""
    engine = semtwin.LiveEngine(setup, start, lossless=True)
    engine.start()
    engine.push(frame, name="probe", index=0)
    engine.stop()
    outline = engine.drain()[0]["outline_px"]
    x0, y0 = np.floor(outline.min(axis=0)).astype(int) - 4
    x1, y1 = np.ceil(outline.max(axis=0)).astype(int) + 4
    return max(x0, 0), max(y0, 0), x1, y1


def bad_frame(kind, good, rng, box):
    h, w = good.shape
    if kind == "black":
        return np.zeros_like(good)
    if kind == "noise":
        return rng.integers(0, 256, size=good.shape, dtype=np.uint8)
    if kind == "truncated":
        return good[: h // 3].copy()
    if kind == "wrong_size":
        return cv2.resize(good, (w // 2, h // 2), interpolation=cv2.INTER_AREA)
    if kind == "covered":
        covered = good.copy()
        x0, y0, x1, y1 = box
        covered[y0:y1, x0:x1] = int(np.median(good))
        return covered
    if kind == "nan":
        f = good.astype(np.float32) / 255.0
        f[h // 2, w // 2] = np.nan
        return f
    if kind == "int64":
        return good.astype(np.int64)
    raise ValueError(kind)


def schedule(count, bad_every):
    """(index, kind or None, good frame number) for each frame of the run."""
    out, bad_seen, good_seen = [], 0, 0
    for i in range(count):
        if bad_every and i % bad_every == bad_every - 1:
            out.append((i, BAD_KINDS[bad_seen % len(BAD_KINDS)], good_seen))
            bad_seen += 1
        else:
            out.append((i, None, good_seen))
            good_seen += 1
    return out


STATUS_CODES = {"tracked": 0, "low_confidence": 1, "lost": 2, "refused": 3}


def soak_engine(args, setup, frames, start, box):
    rng = np.random.default_rng(1)
    plan = schedule(args.frames, args.bad_every)
    # The accounting is allocated up front (a code and a count per frame, one message per kind),
    # so that the resident memory measured is the engine's, not this script's growing records.
    status = np.full(len(plan), -1, np.int8)
    results_per_frame = np.zeros(len(plan), np.int16)
    messages = {}

    def account(r):
        i = r["frame"]
        results_per_frame[i] += 1
        status[i] = STATUS_CODES[r["status"]]
        kind = plan[i][1]
        if kind and kind not in messages:
            messages[kind] = r["message"]

    engine = semtwin.LiveEngine(setup, start, lossless=True)
    engine.start()
    samples = []
    began = time.perf_counter()
    baseline = None
    for i, kind, g in plan:
        good = frames[g % len(frames)]
        frame = good if kind is None else bad_frame(kind, good, rng, box)
        try:
            engine.push(frame, name=kind or f"good{g % len(frames)}", index=i, time_s=i / RATE_HZ)
        except ValueError as error:
            status[i] = STATUS_CODES["refused"]
            messages.setdefault(kind, str(error))
        for r in engine.drain():
            account(r)
        if i % 250 == 0 or i == len(plan) - 1:
            rss, fds, threads = process_figures()
            samples.append({"frame": i, "rss_mb": rss, "fds": fds, "threads": threads,
                            "seconds": time.perf_counter() - began})
            if i == 500:
                baseline = samples[-1]
            print(f"engine: frame {i}: {rss:.1f} MB resident, {fds} descriptors, {threads} threads", flush=True)
    engine.wait(60)
    engine.stop()
    for r in engine.drain():
        account(r)
    rss, fds, threads = process_figures()
    samples.append({"frame": len(plan), "rss_mb": rss, "fds": fds, "threads": threads,
                    "seconds": time.perf_counter() - began})

    names = {v: k for k, v in STATUS_CODES.items()}
    problems = []
    for i, kind, _ in plan:
        got = names.get(int(status[i]), "missing")
        if kind in REFUSED_AT_PUSH:
            if got != "refused" or results_per_frame[i]:
                problems.append(f"frame {i} ({kind}): should be refused at push, got {got}")
        elif results_per_frame[i] != 1:
            problems.append(f"frame {i} ({kind or 'good'}): {results_per_frame[i]} results")
        elif kind in ("black", "noise", "truncated", "wrong_size") and got != "lost":
            problems.append(f"frame {i} ({kind}): mapped as {got}")
    by_kind = {}
    for i, kind, _ in plan:
        entry = by_kind.setdefault(kind or "good", {})
        got = names.get(int(status[i]), "missing")
        entry[got] = entry.get(got, 0) + 1
    return {"frames": len(plan), "seconds": samples[-1]["seconds"], "samples": samples, "baseline": baseline,
            "by_kind": by_kind, "messages": messages, "problems": problems[:20], "problem_count": len(problems),
            "stats": {k: v for k, v in engine.stats().items() if not isinstance(v, str)}}


def write_batch_folder(folder, count, bad_every, frames, names, box):
    """One file per frame: symlinks to the replay's frames and to one file of each bad kind."""
    os.makedirs(folder, exist_ok=True)
    for old in os.listdir(folder):
        os.remove(os.path.join(folder, old))
    bad_dir = folder + "_bad"
    os.makedirs(bad_dir, exist_ok=True)
    rng = np.random.default_rng(2)
    good = frames[0]
    with open(os.path.join(REPLAY, names[0]), "rb") as f:
        png = f.read()
    bad_files = {}
    for kind in BAD_KINDS:
        if kind == "truncated":  # a file cut short: the grabber's write interrupted
            path = os.path.join(bad_dir, "truncated.png")
            open(path, "wb").write(png[: len(png) // 3])
        elif kind == "nan":
            path = os.path.join(bad_dir, "nan.exr")
            cv2.imwrite(path, bad_frame("nan", good, rng, box))
        elif kind == "int64":  # files have no int64: an empty file and text under an image's name instead
            path = os.path.join(bad_dir, "empty.png")
            open(path, "wb").close()
            bad_files["not_an_image"] = os.path.join(bad_dir, "not_an_image.png")
            open(bad_files["not_an_image"], "w").write("this is not an image\n")
        else:
            path = os.path.join(bad_dir, kind + ".png")
            cv2.imwrite(path, bad_frame(kind, good, rng, box))
        bad_files[kind if kind != "int64" else "empty"] = path
    kinds = list(bad_files)
    plan = []
    for i, kind, g in schedule(count, bad_every):
        if kind is None:
            target, label = os.path.join(REPLAY, names[g % len(names)]), None
        else:
            label = kinds[(i // bad_every) % len(kinds)]
            target = bad_files[label]
        ext = os.path.splitext(target)[1]
        os.symlink(target, os.path.join(folder, f"frame_{i:05d}{ext}"))
        plan.append((i, label))
    return plan


def soak_batch(args, frames, names, box):
    folder = os.path.join(args.out, "frames")
    plan = write_batch_folder(folder, args.frames, args.bad_every, frames, names, box)
    track_csv = os.path.join(args.out, "batch_track.csv")
    log_path = os.path.join(args.out, "batch.log")
    if os.path.exists(track_csv):
        os.remove(track_csv)
    with open(log_path, "w") as log:
        began = time.perf_counter()
        run = subprocess.Popen([os.path.join(ROOT, "scripts", "semtwin"), "map", "--frames", folder, "--out", track_csv],
                               stdout=log, stderr=subprocess.STDOUT)
        samples = []
        while run.poll() is None:
            try:
                rss, fds, threads = process_figures(run.pid)
                # The rows go to track.csv.partial while the run goes on (safe_writes.RowFile).
                growing = track_csv + safe_writes.PARTIAL_SUFFIX
                rows = sum(1 for _ in open(growing)) - 1 if os.path.exists(growing) else 0
                samples.append({"seconds": time.perf_counter() - began, "rows": rows, "rss_mb": rss, "fds": fds,
                                "threads": threads})
                if len(samples) % 30 == 1:
                    print(f"batch: {rows} rows: {rss:.1f} MB resident, {fds} descriptors, {threads} threads",
                          flush=True)
            except (FileNotFoundError, ProcessLookupError):
                pass
            time.sleep(1.0)
    rows = list(csv.DictReader(open(track_csv))) if os.path.exists(track_csv) else []
    by_frame = {}
    for row in rows:
        by_frame.setdefault(int(row["frame"]), []).append(row)
    problems = [f"frame {i} ({kind or 'good'}): {len(by_frame.get(i, []))} rows" for i, kind in plan
                if len(by_frame.get(i, [])) != 1]
    by_kind, messages = {}, {}
    for i, kind in plan:
        got = by_frame.get(i, [{}])[0]
        entry = by_kind.setdefault(kind or "good", {})
        entry[got.get("status", "missing")] = entry.get(got.get("status", "missing"), 0) + 1
        if kind and kind not in messages:
            messages[kind] = got.get("message", "")
        if kind and got.get("status") not in (None, "lost") and kind != "covered":
            problems.append(f"frame {i} ({kind}): mapped as {got.get('status')}")
    with_rows = [s for s in samples if s["rows"] > 0]
    return {"frames": len(plan), "rows": len(rows), "exit_code": run.returncode,
            "seconds": time.perf_counter() - began, "samples": samples[::10] + samples[-1:],
            "first_row": with_rows[0] if with_rows else None, "by_kind": by_kind, "messages": messages,
            "problems": problems[:20], "problem_count": len(problems)}


def figures(samples, key):
    values = [s[key] for s in samples]
    return {"start": values[0], "peak": max(values), "end": values[-1]}


def json_value(value):
    """What json cannot write by itself: numpy arrays (engine.stats() holds vectors, e.g.
    registration_offset_mm) as lists, numpy scalars as numbers."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to the soak report")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=10000)
    p.add_argument("--bad-every", type=int, default=10, help="every N-th frame is bad (0: none)")
    p.add_argument("--part", choices=("engine", "batch", "both"), default="both")
    p.add_argument("--segment", default="0:18", help="FIRST:LAST frames of the replay to loop")
    p.add_argument("--out", default=os.path.join(ROOT, "out", "soak"))
    args = p.parse_args()
    args.out = os.path.abspath(args.out)  # the batch folder's links must resolve from anywhere
    try:
        segment = tuple(int(v) for v in args.segment.split(":"))
        assert len(segment) == 2 and 0 <= segment[0] < segment[1] <= 75
    except (ValueError, AssertionError):
        p.error(f"--segment {args.segment!r}: give FIRST:LAST with 0 <= FIRST < LAST <= 75")
    if args.frames < 1 or args.bad_every < 0:
        p.error("--frames must be 1 or more and --bad-every 0 or more")
    os.makedirs(args.out, exist_ok=True)
    setup = semtwin.load_setup(SETUP)
    names, frames, start = replay_frames(segment)
    box = marker_box(setup, frames[0], start)
    report = {"frames": args.frames, "bad_every": args.bad_every, "segment": list(segment),
              "marker_box": [int(v) for v in box]}
    if args.part in ("engine", "both"):
        e = soak_engine(args, setup, frames, start, box)
        report["engine"] = e
        print(f"engine: {e['frames']} frames in {e['seconds']:.0f} s; resident MB {figures(e['samples'], 'rss_mb')}; "
              f"descriptors {figures(e['samples'], 'fds')}; threads {figures(e['samples'], 'threads')}; "
              f"{e['problem_count']} problems", flush=True)
    if args.part in ("batch", "both"):
        b = soak_batch(args, frames, names, box)
        report["batch"] = b
        if b["samples"]:
            print(f"batch: {b['rows']} rows of {b['frames']} frames in {b['seconds']:.0f} s, exit {b['exit_code']}; "
                  f"resident MB {figures(b['samples'], 'rss_mb')}; descriptors {figures(b['samples'], 'fds')}; "
                  f"threads {figures(b['samples'], 'threads')}; {b['problem_count']} problems", flush=True)
    with open(os.path.join(args.out, "soak.json"), "w") as f:
        json.dump(report, f, indent=1, default=json_value)
    print(f"report: {os.path.join(args.out, 'soak.json')}")
    failed = any(report.get(part, {}).get("problem_count") for part in ("engine", "batch"))
    failed = failed or report.get("batch", {}).get("exit_code", 0) != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
