"""semtwin: a digital twin of a nanomanipulation station inside a scanning electron microscope.

`import semtwin` works in plain Python (Debian's python3) and inside Blender: the numeric core is
the compiled extension `semtwin._native`; everything that needs `bpy` lives in `semtwin.blender`
and is imported only when the add-on registers. Lengths are millimetres, angles degrees.
"""

bl_info = {
    "name": "semtwin",
    "author": "semtwin developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > semtwin",
    "description": "Digital twin of an SEM nanomanipulation station: rig, virtual IR camera, mapping",
    "category": "3D View",
}

import os as _os

# OpenCV reads EXR (the render passes) only if asked to before its first EXR read.
_os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")

try:
    from . import _native
except ImportError as error:  # the extension is built into this folder by CMake
    raise ImportError(
        "semtwin's compiled core (semtwin/_native*.so) is missing or does not match this Python; "
        "run scripts/setup to build it (" + str(error) + ")"
    ) from error

from ._native import (  # noqa: E402  (re-exported API)
    CollisionWorld,
    Error,
    FrameMapper,
    IrRenderer,
    KinematicTree,
    LiveEngine,
    PoseEstimate,
    PositBranch,
    ReferenceMap,
    RefinedPose,
    Setup,
    StaticFrameAverage,
    SurfFeatures,
    build_reference_map,
    estimate_pose,
    find_homography,
    homography_dlt,
    load_setup,
    match,
    parse_setup,
    pose_scaled_orthographic,
    posit,
    posit_coplanar,
    refine_pose,
    simulate_ir_capture,
    surf,
)


def register():
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
