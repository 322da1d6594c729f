"""The mapping as a run over many frames, without Blender: reference map from a render on disk,
frames in, one CSV row per frame out. The Blender side (semtwin.blender.map_run) adds the rig,
the reference render and keyframes on top of this."""

import json
import math
import sys
import time

import cv2
import numpy as np

from . import _native, safe_writes
from .frames import FrameError, frames

CSV_TAIL = ("reprojection_px", "matches", "inliers")
# Appended after the original columns, which keep their names and order: when the frame arrived,
# how long it took to map, why it is low-confidence or lost, and each mapped joint's 1 sigma.
CSV_LIVE = ("time_s", "latency_ms", "message")


def marker_mask_from_index_pass(index_path, sidecar):
    """Pixels where the object-index pass shows the marker's body."""
    index = cv2.imread(index_path, cv2.IMREAD_UNCHANGED)
    if index is None:
        raise ValueError(f"{index_path}: cannot read the object-index pass")
    if index.ndim == 3:
        index = index[..., 0]
    marker_body = None
    setup = _native.load_setup(sidecar["setup"])
    for key, body in sidecar["body_of_index"].items():
        if body == setup.marker.body:
            marker_body = int(key)
    return np.rint(index).astype(np.int32) == marker_body


def marker_pixel_box(setup, joints, margin_px=40):
    """The pixel box (x0, y0, x1, y1; x1, y1 exclusive) holding the marker's plate and cubes in the
    IR camera at `joints`, grown by margin_px (the SURF descriptors' and the photometric step's
    neighbourhoods reach that far beyond the marker), clamped to the frame; None when part of the
    marker is behind the camera."""
    return _native.IrRenderer(setup).marker_box(joints, margin_px)


def reference_from_render(setup, sidecar_path, hessian_threshold=_native.HESSIAN_THRESHOLD):
    """The reference map of a render written by `semtwin render --passes index` (its sidecar JSON
    names the image, the passes and the joints it was taken at)."""
    with open(sidecar_path, encoding="utf-8") as f:
        sidecar = json.load(f)
    image = cv2.imread(sidecar["image"], cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError(f"{sidecar['image']}: cannot read the reference render")
    mask = None
    if "index" in sidecar.get("passes", {}):
        mask = marker_mask_from_index_pass(sidecar["passes"]["index"], sidecar)
    return _native.build_reference_map(setup, image, mask, sidecar["joints"], hessian_threshold), sidecar["joints"]


class Progress:
    """A one-line progress bar on the terminal for long runs."""

    def __init__(self, total=None, stream=sys.stderr):
        self.total, self.stream, self.started = total, stream, time.perf_counter()

    def update(self, done, status):
        if not self.stream.isatty() and done % 10 and done != self.total:
            return
        rate = done / max(time.perf_counter() - self.started, 1e-9)
        if self.total:
            filled = int(30 * done / self.total)
            bar = "#" * filled + "-" * (30 - filled)
            line = f"[{bar}] {done}/{self.total} {rate:5.1f} frames/s  {status}"
        else:
            line = f"{done} frames {rate:5.1f} frames/s  {status}"
        end = "\r" if self.stream.isatty() else "\n"
        self.stream.write(line[:110].ljust(110) + end)
        self.stream.flush()

    def close(self):
        if self.stream.isatty():
            self.stream.write("\n")


class TrackWriter:
    """track.csv: frame,status,<the joints that carry the marker>,reprojection_px,matches,inliers,
    time_s,latency_ms,message,sigma.<joint>... A lost frame writes no joint values (the twin kept
    its last good state), and its message says why. Refuses an unwritable path with ValueError.
    The rows go to track.csv.partial as they come and close() publishes them as track.csv
    (safe_writes.RowFile): an interrupted run keeps the rows so far and never half a file."""

    def __init__(self, path, joint_names):
        self.joint_names = list(joint_names)
        self.file = safe_writes.CsvRows(path, ["frame", "status", *self.joint_names, *CSV_TAIL, *CSV_LIVE,
                                               *(f"sigma.{j}" for j in self.joint_names)])

    def write(self, frame, result):
        lost = result["status"] == "lost"
        joints = ["" if lost else f"{result['joints'][j]:.6f}" for j in self.joint_names]
        sigma = result.get("sigma") or {}
        sigmas = ["" if lost or j not in sigma else f"{sigma[j]:.6f}" for j in self.joint_names]
        time_s, latency = result.get("time_s"), result.get("latency_ms")
        self.file.writerow([frame, result["status"], *joints,
                            "" if lost else f"{result['reprojection_px']:.4f}", result["matches"], result["inliers"],
                            "" if time_s is None else f"{time_s:.4f}", "" if latency is None else f"{latency:.2f}",
                            result.get("message", ""), *sigmas])

    def close(self):
        self.file.close()


def lost_result(message):
    return {"status": "lost", "message": message, "joints": {}, "reprojection_px": math.nan, "matches": 0,
            "inliers": 0}


def summary_line(results):
    tally = Tally()
    for r in results:
        tally.add(r)
    return tally.line()


class Tally:
    """What the summary line says, counted as results go by, so a whole shift needs no list of them."""

    def __init__(self):
        self.frames = 0
        self.counts = {"tracked": 0, "low_confidence": 0, "lost": 0}
        self.reprojection_sum = 0.0

    def add(self, r):
        self.frames += 1
        self.counts[r["status"]] = self.counts.get(r["status"], 0) + 1
        if r["status"] != "lost":
            self.reprojection_sum += r["reprojection_px"]

    def line(self):
        mapped = self.frames - self.counts["lost"]
        mean = f"{self.reprojection_sum / mapped:.3f} px" if mapped else "n/a"
        return (f"{self.frames} frames: {self.counts['tracked']} tracked, {self.counts['low_confidence']} "
                f"low-confidence, {self.counts['lost']} lost; mean reprojection {mean}")


def map_frames(mapper, source, on_result=None, render=None, max_renders=2, average=1, setup=None, settled_takes=0):
    """Maps every frame of `source` (see semtwin.frames.frames). on_result(index, name, image, result) is
    called per frame; unreadable frames come back as lost results. With `render`, each mapped
    frame is corrected against renders of the twin (process_with_render_loop), the best view refined
    with `settled_takes` more renders of its own noise. With average > 1,
    each frame is first averaged with the frames before it while the scene stays still (up to
    `average` of them: semtwin.StaticFrameAverage), the temporal noise filter for a static stage, in
    linear radiance through the camera's response when `setup` is given; result["averaged"] says
    how many frames went in."""
    averager = _native.StaticFrameAverage(max_frames=average, setup=setup) if average > 1 else None
    results = []
    started = time.perf_counter()
    for index, name, image in frames(source):
        arrived = time.perf_counter()
        if isinstance(image, FrameError):
            result = lost_result(str(image))
            if averager is not None:
                averager.reset()
        else:
            mapped = image
            if averager is not None:
                mapped = averager.push(image)
            if render is not None:
                result = mapper.process_with_render_loop(mapped, render, max_renders, settled_takes)
            else:
                result = mapper.process(mapped)
            result["averaged"] = averager.count if averager is not None else 1
        result["name"] = name
        result["time_s"] = arrived - started
        result["latency_ms"] = 1000 * (time.perf_counter() - arrived)
        results.append(result)
        if on_result:
            on_result(index, name, None if isinstance(image, FrameError) else image, result)
    return results
