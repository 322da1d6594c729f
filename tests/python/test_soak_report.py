"""scripts/soak.py writes its report with the engine's stats in it: they hold numpy vectors
(registration_offset_mm, ...), which json.dump(default=float) could not write (the soak ran, then
stopped with a TypeError before writing soak.json)."""
import importlib.util
import json
import os

import numpy as np
import pytest

from conftest import ROOT


def load_soak():
    spec = importlib.util.spec_from_file_location("soak", os.path.join(ROOT, "scripts", "soak.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_report_values_from_numpy_are_written():
    soak = load_soak()
    report = {"stats": {"registration_offset_mm": np.array([0.5, -1.0, 2.0]), "mapped": np.int64(7),
                        "rate_hz": np.float32(25.0), "latency_p50_ms": 9.8}}
    back = json.loads(json.dumps(report, default=soak.json_value))
    assert back["stats"] == {"registration_offset_mm": [0.5, -1.0, 2.0], "mapped": 7, "rate_hz": 25.0,
                             "latency_p50_ms": 9.8}


def test_the_engines_own_stats_are_written():
    import semtwin

    soak = load_soak()
    _, _, start = soak.replay_frames((0, 1))
    engine = semtwin.LiveEngine(semtwin.load_setup(soak.SETUP), start, lossless=True)
    stats = {k: v for k, v in engine.stats().items() if not isinstance(v, str)}
    assert json.loads(json.dumps(stats, default=soak.json_value)).keys() == stats.keys()


def test_other_objects_are_refused():
    with pytest.raises(TypeError):
        json.dumps({"x": object()}, default=load_soak().json_value)
