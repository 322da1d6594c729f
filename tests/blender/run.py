"""Runs the Blender test suite with pytest inside Blender:
    blender --background --factory-startup --python-exit-code 1 --python tests/blender/run.py -- [pytest args]
"""
import os
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main([HERE, "-p", "no:cacheprovider", *args])
if code != 0:
    raise SystemExit(int(code))
