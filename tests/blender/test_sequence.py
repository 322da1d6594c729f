"""A captured trajectory through all five stage joints (Cycles renders through the IR camera
model, each frame its own noise), mapped by `semtwin map`'s code, against the truth: the short
form of the 100-frame sequence of docs/mapping.md, for CI."""
import csv
import os
import shutil

import bpy
import numpy as np

from semtwin import sequences, trajectories
from semtwin.blender import rig as rig_module
from semtwin.blender import map_run

from conftest import REFERENCE

# Six frames (of the 100): every joint moves from the first. Cycles renders through the IR camera
# model, 16 samples, rendered once by scripts/make_cycles_test_frames.py (tests/data/cycles_sequence).
FRAMES = 6
CAPTURED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "cycles_sequence")


def test_a_trajectory_through_every_stage_joint_is_followed(tmp_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = rig_module.build_rig(REFERENCE)
    _, kin = rig_module.setup_of(rig)
    names = kin.joints_moving("marker")
    # The first frames of `semtwin sequence`'s 100-frame trajectory: the same moves per frame, and
    # the frames on disk were rendered at them.
    trajectory = sequences.stage_trajectory(100, kin)[:FRAMES]
    _, truth = trajectories.read_truth(os.path.join(CAPTURED, "truth.csv"))
    for n in names:
        assert np.allclose(truth[n], [q[n] for q in trajectory], atol=1e-6), n
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in range(FRAMES):
        shutil.copyfile(os.path.join(CAPTURED, f"frame_{i:04d}.png"), frames / f"frame_{i:04d}.png")
    # The moves cover every joint: the test would mean little if one stood still.
    spans = {n: max(q[n] for q in trajectory) - min(q[n] for q in trajectory) for n in names}
    assert all(span > 0 for span in spans.values()), spans

    # The same Cycles frames mapped twice: against Cycles references (the mapping waits for each;
    # 64 samples map these frames as 128 did, within 7 um, at half the render time: docs/live.md),
    # and on the live engine against native ones (`semtwin map`'s default).
    for kind in ("cycles", "native"):
        out = tmp_path / f"track_{kind}.csv"
        if kind == "cycles":
            results = map_run.run_map(REFERENCE, str(frames), str(out), samples=64)
        else:
            results = map_run.run_map_live(REFERENCE, str(frames), str(out))
        assert all(r["status"] != "lost" for r in results), [r["message"] for r in results]
        check_track(out, trajectory, names, kind)


def check_track(out, trajectory, names, kind):
    with open(out, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == FRAMES
    errors = {n: np.array([float(row[n]) - q[n] for row, q in zip(rows, trajectory)]) for n in names}
    for n in ("stage.rz",):  # a full-turn joint: compare on the circle
        errors[n] = (errors[n] + 180.0) % 360.0 - 180.0
    rms = {n: float(np.sqrt(np.mean(e ** 2))) for n, e in errors.items()}
    print(kind, "references: per-joint RMS over", FRAMES, "frames:", ", ".join(f"{n} {v:.4f}" for n, v in rms.items()))
    reprojection = np.mean([float(row["reprojection_px"]) for row in rows])
    print(f"mean reprojection {reprojection:.3f} px")
    # Single frames (no averaging: the stage moves), 16 Cycles samples, through the camera model.
    # Bounds a little above what was measured here (docs/mapping.md), far under the paper's.
    for n in ("stage.x", "stage.y", "stage.z"):
        assert rms[n] < 0.25, (n, rms[n])
    assert rms["stage.rz"] < 1.0
    assert rms["stage.tilt"] < 1.0
    assert reprojection < 0.5
