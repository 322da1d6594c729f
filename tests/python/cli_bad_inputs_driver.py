"""Runs `semtwin <verb> ...` bad-input cases in one headless Blender (cli.main in process, one
start-up for all of them) and prints each case's exit code and error text as a JSON line.
Started by test_cli_bad_inputs.py:
    blender --background --factory-startup --python-exit-code 1 --python cli_bad_inputs_driver.py -- CASES.json"""
import contextlib
import io
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

from semtwin import cli  # noqa: E402

cases = json.load(open(sys.argv[sys.argv.index("--") + 1]))
for argv in cases:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as e:  # argparse's own refusals
            code = e.code
    print("CASE " + json.dumps({"argv": argv, "code": code, "stderr": err.getvalue()}), flush=True)
