"""Renders the Cycles captured frames the Blender tests read from tests/data (Cycles, 16 samples,
through the IR camera model, each frame its own seed), so that CI maps real Cycles frames without
spending minutes rendering them again. Runs inside headless Blender; rerun after a change to the
reference set-up's scene or to the camera model, and commit what it writes:

    blender --background --factory-startup -noaudio --python-exit-code 1 \\
      --python scripts/make_cycles_test_frames.py

tests/data/cycles_sequence: the first 6 frames of `semtwin sequence`'s 100-frame trajectory and
truth.csv. tests/data/cycles_mapping: home, stage.x +0.5 mm twice (other seeds) and the same view
with the marker hidden."""

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import bpy  # noqa: E402

from semtwin import sequences  # noqa: E402
from semtwin.blender import rig as rig_module  # noqa: E402

REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
DATA = os.path.join(ROOT, "tests", "data")
SEQUENCE_FRAMES = 6
SAMPLES = 16


def main():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = rig_module.build_rig(REFERENCE)
    _, kin = rig_module.setup_of(rig)
    folder = os.path.join(DATA, "cycles_sequence")
    os.makedirs(folder, exist_ok=True)
    trajectory = sequences.stage_trajectory(100, kin)[:SEQUENCE_FRAMES]
    for i, q in enumerate(trajectory):
        sequences.render_captured(rig, q, os.path.join(folder, f"frame_{i:04d}.png"), SAMPLES, seed=3000 + i)
    sequences.write_truth(os.path.join(folder, "truth.csv"), kin.joints_moving("marker"), trajectory)

    folder = os.path.join(DATA, "cycles_mapping")
    os.makedirs(folder, exist_ok=True)
    marker = bpy.data.objects["body:marker"]
    for name, joints, seed, hidden in (("home", {}, 11, False), ("x_plus_half", {"stage.x": 13.0}, 12, False),
                                       ("x_plus_half_no_marker", {"stage.x": 13.0}, 13, True),
                                       ("x_plus_half_again", {"stage.x": 13.0}, 14, False),
                                       ("x_plus_5", {"stage.x": 18.0}, 15, False)):
        marker.hide_render = hidden
        sequences.render_captured(rig, kin.validate(dict(kin.home(), **joints)), os.path.join(folder, name + ".png"),
                                  SAMPLES, seed)
        marker.hide_render = False
    print("make_cycles_test_frames: written to", DATA)


main()
