"""Architecture B from the command line and Python: `semtwin control` on the simulated plant
(control.csv, the log), bad targets refused before anything moves, and the plant's bindings."""
import csv
import os
import subprocess

import pytest

import semtwin
from semtwin import _native, control
from conftest import ROOT

SEMTWIN = os.path.join(ROOT, "scripts", "semtwin")
MOTORISED = os.path.join(ROOT, "scenes", "hitachi_s4500_motorised.json")


def run_semtwin(*args):
    return subprocess.run([SEMTWIN, *args], capture_output=True, text=True, timeout=600)


def test_control_verb_writes_control_csv_and_log(tmp_path):
    targets = tmp_path / "targets.csv"
    targets.write_text("stage.x,stage.y\n30,\n,12.6\n")  # out of limits; then 0.1 mm of y
    out = tmp_path / "control.csv"
    run = run_semtwin("control", "--plant", "sim:4", "--targets", str(targets), "--out", str(out),
                      "--settle-frames", "4", "--tolerance-mm", "0.02", "--tolerance-deg", "0.2")
    assert run.returncode == 0, run.stdout + run.stderr
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 2
    for column in ("setpoint.stage.x", "status", "reason", "stage.y", "true.stage.y", "open_loop.stage.y",
                   "steps", "frames", "true.left.c", "open_loop.left.c"):
        assert column in rows[0], column
    assert rows[0]["status"] == "refused"
    assert "stage.x" in rows[0]["reason"] and "outside its limits" in rows[0]["reason"]
    assert int(rows[0]["steps"]) == 0
    assert rows[1]["status"] == "reached", rows[1]["reason"]
    assert float(rows[1]["setpoint.stage.y"]) == pytest.approx(12.6)
    assert float(rows[1]["setpoint.stage.x"]) == pytest.approx(12.5)  # the other joints keep their values
    assert abs(float(rows[1]["true.stage.y"]) - 12.6) < 0.03
    assert abs(float(rows[1]["stage.y"]) - 12.6) <= 0.02
    assert int(rows[1]["steps"]) > 0 and int(rows[1]["frames"]) > 0
    assert float(rows[1]["open_loop.stage.y"]) != float(rows[1]["true.stage.y"])
    log = (tmp_path / "control.log").read_text().splitlines()
    assert log[0] == "wall_time\tclock_s\tkind\tjoint\tdetail"
    kinds = {line.split("\t")[2] for line in log[1:]}
    assert {"setpoint", "move", "measure", "result"} <= kinds
    assert all(line.split("\t")[0].endswith("Z") for line in log[1:])


def test_an_interrupted_control_run_stops_the_motion_at_once_and_keeps_its_rows(tmp_path):
    """SIGTERM (or Ctrl-C) while a set-point is being driven: the emergency stop ends the move at
    the next frame instead of after the set-point, the row says so, and control.csv is published
    with the rows so far (as `semtwin control`, which installs the same handlers)."""
    import signal
    import threading

    from semtwin import safe_writes

    targets = tmp_path / "targets.csv"
    targets.write_text("stage.y\n12.6\n12.7\n12.8\n")
    out = tmp_path / "control.csv"

    def say(line):
        if "set-points on" in line:  # the first set-point is about to be driven
            threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGTERM)).start()

    handlers = {n: signal.getsignal(n) for n in safe_writes.TERMINATION_SIGNALS}
    try:
        safe_writes.raise_on_termination()
        with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
            control.run_control(MOTORISED, "sim:4", str(targets), str(out), say=say, settle_frames=4,
                                tolerance_mm=0.02, tolerance_deg=0.2)
    finally:
        for n, h in handlers.items():
            signal.signal(n, h)
    rows = list(csv.DictReader(out.open()))
    assert 1 <= len(rows) < 3, rows
    assert rows[-1]["status"] == "stopped" and "emergency" in rows[-1]["reason"], rows[-1]
    assert not os.path.exists(str(out) + ".partial")


def test_bad_targets_are_refused_before_anything_moves(tmp_path):
    targets = tmp_path / "targets.csv"
    targets.write_text("stage.x,stage.q\n12,1\n")
    run = run_semtwin("control", "--targets", str(targets), "--out", str(tmp_path / "c.csv"))
    assert run.returncode != 0
    assert "column 'stage.q' is not an actuated joint" in run.stderr
    targets.write_text("stage.x\nabc\n")
    with pytest.raises(ValueError, match=r"line 2, column 'stage.x': 'abc' is not a number"):
        control.run_control(MOTORISED, "sim", str(targets), str(tmp_path / "c.csv"))
    with pytest.raises(ValueError, match="expected sim, sim:SEED"):
        control.run_control(MOTORISED, "robot", str(targets), str(tmp_path / "c.csv"))
    with pytest.raises(ValueError, match="declares no actuators"):
        control.run_control(os.path.join(ROOT, "scenes", "hitachi_s4500.json"), "sim", str(targets),
                            str(tmp_path / "c.csv"))


def test_simulated_plant_from_python():
    setup = semtwin.load_setup(MOTORISED)
    assert [a.joint for a in setup.actuators][:5] == ["stage.x", "stage.y", "stage.z", "stage.tilt", "stage.rz"]
    plant = _native.SimulatedPlant(setup, seed=5)
    assert plant.axis("stage.x")["step"] == pytest.approx(0.0005)
    plant.move_steps("stage.x", 400)
    assert plant.status("stage.x")["state"] == "moving"
    plant.wait(0.5)
    assert plant.status("stage.x") == {"state": "done", "counted_steps": 400, "message": ""}
    assert plant.counted_value("stage.x") == pytest.approx(12.7)
    assert plant.truth["stage.x"] != pytest.approx(12.7, abs=1e-4)  # backlash, pitch: the truth differs
    with pytest.raises(ValueError, match="exceeds its 4000 steps per command"):
        plant.move_steps("stage.x", 5000)
    plant.emergency_stop()
    with pytest.raises(semtwin.Error, match="emergency stop"):
        plant.move_steps("stage.x", 1)


def test_actuators_say_how_far_a_counted_move_may_end_from_its_steps():
    setup = semtwin.load_setup(MOTORISED)
    x = next(a for a in setup.actuators if a.joint == "stage.x")
    assert (x.travel_error, x.reversal_error_steps) == (0.01, 20)  # the stage's datasheet
    stick = next(a for a in setup.actuators if a.drive == "stick_slip")
    assert (stick.travel_error, stick.reversal_error_steps) == (0.3, 0)  # a stick-slip drive's default
    text = open(MOTORISED, encoding="utf-8").read()
    with pytest.raises(ValueError, match=r"travel_error.*must be a fraction in \[0, 1\)"):
        _native.parse_setup(text.replace('"travel_error": 0.01', '"travel_error": 1.5', 1))
    with pytest.raises(ValueError, match="reversal_error_steps.*must be a number of steps, 0 or more"):
        _native.parse_setup(text.replace('"reversal_error_steps": 20', '"reversal_error_steps": -1', 1))


def test_the_simulated_camera_takes_a_model_from_the_camera_family():
    from semtwin.camera_family import CAMERA_RANGES, draw_camera
    import numpy as np

    camera = draw_camera(np.random.default_rng(4))
    assert all(lo <= camera[k] <= hi for k, (lo, hi) in CAMERA_RANGES.items())
    assert camera == draw_camera(np.random.default_rng(4))  # a seed names one camera
    station = control.open_station(MOTORISED, plant="sim:2", camera_model=camera, fast_painter=True,
                                   register_frames=2)
    assert station.state()["phase"] == "idle"  # registered at home, nothing commanded
    with pytest.raises(ValueError, match="camera_model has no parameter 'gama'"):
        control.open_station(MOTORISED, plant="sim:2", camera_model={"gama": 0.5})
    with pytest.raises(ValueError, match=r"camera_model\['gamma'\] is not a number"):
        control.open_station(MOTORISED, plant="sim:2", camera_model={"gamma": "bright"})
    with pytest.raises(ValueError, match="camera_model: simulate_ir_capture: vignetting must lie in"):
        control.open_station(MOTORISED, plant="sim:2", camera_model={"vignetting": 2.0})
    with pytest.raises(ValueError, match="plant 'tcp:127.0.0.1:9' has a real one"):
        control.open_station(MOTORISED, plant="tcp:127.0.0.1:9", camera_model={"gamma": 0.5})
