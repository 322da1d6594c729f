"""Keeps edits made outside set_joints (UI sliders, keyframes, Python) within the joints' limits and
steps: after each depsgraph update the rig is snapped, or put back to its last good state."""

import bpy
from bpy.app.handlers import persistent

from . import rig as rig_module

_state = {"error": None, "busy": False, "warnings": []}


def last_error():
    """The last refused edit's message, for the panel (None when all is well)."""
    return _state["error"]


def proximity_warnings():
    """The pairs nearer than their warning distance at the last update, nearest first."""
    return _state["warnings"]


@persistent
def _after_update(scene, depsgraph=None):
    if _state["busy"]:
        return
    rig = rig_module.find_rig(scene)
    if rig is None:
        return
    _state["busy"] = True
    try:
        error = rig_module.enforce_limits(rig)
        if error:
            _state["error"] = error
            print("semtwin:", error)
        _state["warnings"] = rig_module.update_proximity(rig, scene)
    except Exception as error:  # a handler must never take Blender down
        _state["error"] = f"semtwin: could not check the joints: {error}"
    finally:
        _state["busy"] = False


def register():
    if _after_update not in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.append(_after_update)


def unregister():
    if _after_update in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_after_update)
