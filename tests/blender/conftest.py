"""Tests that run inside headless Blender (tests/blender/run.py starts pytest there)."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
REFERENCE = os.path.join(ROOT, "scenes", "hitachi_s4500.json")


@pytest.fixture
def rig():
    """A freshly built reference rig in an empty scene."""
    import bpy

    from semtwin.blender import rig as rig_module

    bpy.ops.wm.read_factory_settings(use_empty=True)
    return rig_module.build_rig(REFERENCE)


@pytest.fixture
def addon():
    """The add-on registered in an empty scene (its panels, operators and settings), unregistered after."""
    import bpy

    import semtwin

    bpy.ops.wm.read_factory_settings(use_empty=True)
    semtwin.register()
    yield
    semtwin.unregister()
