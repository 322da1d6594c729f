"""Simulated captured sequences: a smooth trajectory through the marker's joints, its frames
rendered by Cycles through the IR camera model, and the truth beside them (`semtwin sequence`,
tests/blender/test_sequence.py, tests/blender/test_mapping.py)."""

import numpy as np

from . import safe_writes


def stage_trajectory(count, kin):
    """A smooth trajectory through the marker's joints around home (mm, degrees), one dict per frame."""
    names = kin.joints_moving("marker")
    home = kin.home()
    amplitude = {"stage.x": 1.5, "stage.y": 1.2, "stage.z": 1.0, "stage.rz": 12.0, "stage.tilt": 6.0}
    out = []
    for i in range(count):
        t = i / max(1, count - 1)
        values = {}
        for k, name in enumerate(names):
            a = amplitude.get(name, 0.0)
            # Starts at home (where the reference is), every joint at its own pace; the stage tilts one way.
            wave = np.sin(2 * np.pi * t * (1 + 0.3 * k))
            values[name] = home[name] + a * (abs(wave) if name == "stage.tilt" else wave)
        out.append(kin.validate(values))
    return out


def render_captured(rig, joints, path, samples, seed):
    """A captured frame at `joints`: the rig set there (the truth, as the real stage went, so no
    motion limit), rendered by Cycles and passed through the IR camera model."""
    from .blender import render, rig as rig_module

    rig_module.set_joints(rig, joints, limit_motion=False)
    return render.render_ir(path, samples=samples, sensor="ir", sensor_seed=seed)


def write_truth(path, names, configurations):
    """truth.csv: a row per frame, a column per joint named."""
    rows = [["frame", *names]] + [[i, *(f"{q[n]:.6f}" for n in names)] for i, q in enumerate(configurations)]
    safe_writes.replace_atomically(path, safe_writes.csv_text(rows))
