"""The command line's rows of the bad-input matrix (docs/reliability.md): each verb refuses bad
arguments with exit code 2 and `semtwin: error: <what is wrong>`, before rendering or writing
anything. All cases run in one headless Blender (tests/python/cli_bad_inputs_driver.py)."""
import json
import os
import re
import subprocess

import pytest

from conftest import DATA, ROOT

REPLAY = os.path.join(DATA, "live_replay")


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli_bad")
    a_file = tmp / "a_file"
    a_file.write_text("in the way\n")
    bad_setup = tmp / "bad.json"
    bad_setup.write_text('{"name": "broken", ')
    no_images = tmp / "no_images"
    no_images.mkdir()
    out = str(tmp / "out")
    rows = [
        (["render", "--joints", "stage.w=1", "--out", out + ".png"], r"stage\.w"),
        (["render", "--joints", "stage.z=1", "--out", out + ".png"], r"joint 'stage\.z': 1 mm is outside its limits"),
        (["render", "--joints", "stage.x:3", "--out", out + ".png"], r"'stage\.x:3' is not of the form name=value"),
        (["render", "--setup", str(bad_setup), "--out", out + ".png"], r"bad\.json: not valid JSON"),
        (["render", "--setup", str(tmp / "missing.json"), "--out", out + ".png"], r"missing\.json: cannot read"),
        (["render", "--out", str(a_file / "x.png")], r"--out .*x\.png: cannot be made, .*a_file is a file"),
        (["render", "--out", str(tmp)], r"--out .*: is a folder; give a file name"),
        (["render", "--samples", "0", "--out", out + ".png"], r"--samples must be 1 or more, got 0"),
        (["build", "--out", str(tmp)], r"--out .*: is a folder"),
        (["map", "--frames", str(tmp / "nowhere"), "--out", out + ".csv"], r"no such file, folder or device"),
        (["map", "--frames", str(no_images), "--out", out + ".csv"], r"the folder holds no images"),
        (["map", "--frames", REPLAY, "--out", str(a_file / "t.csv")], r"--out .*t\.csv: cannot be made"),
        (["map", "--frames", REPLAY, "--out", out + ".csv", "--start", "stage.x=99"], r"stage\.x"),
        (["map", "--frames", REPLAY, "--out", out + ".csv", "--render-loop", "2"], r"needs Cycles references"),
        (["map", "--frames", REPLAY, "--out", out + ".csv", "--save-blend", str(tmp)], r"--save-blend .*: is a folder"),
        (["follow", "--source", "", "--out", out + ".csv"], r"frame source: empty"),
        (["follow", "--source", REPLAY, "--rate", "-1", "--out", out + ".csv"], r"rate"),
        (["follow", "--source", REPLAY, "--duration", "-5", "--out", out + ".csv"], r"duration -5"),
        (["sequence", "--out-dir", str(a_file), "--count", "2"], r"--out-dir .*a_file: is a file, not a folder"),
        (["sequence", "--out-dir", out, "--count", "0"], r"--count must be 1 or more, got 0"),
        (["sequence", "--out-dir", out, "--frames", "2"], r"--frames 2: .*`sequence` takes the number of frames as --count"),
        (["demo", "--seed", "-1", "--out-dir", out], r"--seed must be 0 or more"),
    ]
    cases = tmp / "cases.json"
    cases.write_text(json.dumps([argv for argv, _ in rows]))
    run = subprocess.run(["blender", "--background", "--factory-startup", "-noaudio", "--python-exit-code", "1",
                          "--python", os.path.join(ROOT, "tests", "python", "cli_bad_inputs_driver.py"), "--",
                          str(cases)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    got = [json.loads(line[5:]) for line in run.stdout.splitlines() if line.startswith("CASE ")]
    assert len(got) == len(rows), run.stdout[-3000:]
    return [(argv, message, g, tmp) for (argv, message), g in zip(rows, got)]


def test_every_verb_refuses_bad_arguments_with_what_is_wrong(outcomes):
    for argv, message, got, tmp in outcomes:
        assert got["code"] == 2, (argv, got)
        assert re.search(r"semtwin: error: .*" + message, got["stderr"]), (argv, got["stderr"])
        assert "Traceback" not in got["stderr"], (argv, got["stderr"])


def test_refused_commands_write_nothing(outcomes):
    tmp = outcomes[0][3]
    left = sorted(p.name for p in tmp.iterdir())
    assert left == ["a_file", "bad.json", "cases.json", "no_images"], left
    assert (tmp / "a_file").read_text() == "in the way\n"
