"""Cycles renders of the twin at given configurations, linear float EXR of the marker's box grown by
a margin (the rest black): scenes that another renderer than the twin's native one made, for the
benchmarks to pass through camera models. Runs inside headless Blender:

    blender --background --factory-startup -noaudio --python-exit-code 1 \\
      --python scripts/render_cycles_scenes.py -- SETUP POSITIONS.json OUT_DIR [SAMPLES] [MARGIN_PX]

POSITIONS.json: {"label": {joint: value, ...}, ...}; writes OUT_DIR/<label>.exr (skips those there)."""

import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

from semtwin import _native  # noqa: E402
from semtwin.blender import render as render_module, rig as rig_module  # noqa: E402


def main(argv):
    if len(argv) < 3:
        raise SystemExit(__doc__)
    setup_path, positions_path, out_dir = argv[:3]
    samples = int(argv[3]) if len(argv) > 3 else 128
    margin_px = int(argv[4]) if len(argv) > 4 else 90
    with open(positions_path, encoding="utf-8") as f:
        positions = json.load(f)
    os.makedirs(out_dir, exist_ok=True)
    rig = rig_module.build_rig(setup_path)
    setup, kin = rig_module.setup_of(rig)
    boxes = _native.IrRenderer(setup)
    for label, joints in positions.items():
        path = os.path.join(out_dir, label + ".exr")
        if os.path.exists(path):
            continue
        q = kin.validate(dict(kin.home(), **joints))
        rig_module.set_joints(rig, q, limit_motion=False)
        box = boxes.marker_box(q, margin_px)
        if box is None:
            raise ValueError(f"{label}: the marker is not in front of the camera")
        part = os.path.join(out_dir, label + ".part")  # renamed when whole: an interrupted run leaves no scene
        render_module.render_ir(part + ".exr", samples=samples, region=tuple(box))
        os.replace(part + ".json", os.path.join(out_dir, label + ".json"))
        os.replace(part + ".exr", path)
        print(f"render_cycles_scenes: {label} ({samples} samples, box {tuple(box)})", flush=True)


main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
