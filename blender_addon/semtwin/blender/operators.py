"""Operators: thin wrappers over rig and render functions, errors reported, never raised into Blender."""

import os

import bpy
from bpy.props import IntProperty, StringProperty

from . import render
from . import rig as rig_module


class SEMTWIN_OT_build_rig(bpy.types.Operator):
    """Build the rigged chamber from a set-up description (replaces an earlier rig)"""

    bl_idname = "semtwin.build_rig"
    bl_label = "Build rig"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="Set-up file", subtype="FILE_PATH", default="")

    def execute(self, context):
        path = bpy.path.abspath(self.filepath or context.scene.semtwin_setup_path)
        if not path:
            self.report({"ERROR"}, "choose a set-up file (.json) first")
            return {"CANCELLED"}
        try:
            rig_module.build_rig(path, context.scene)
        except (ValueError, OSError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        context.scene.semtwin_setup_path = path
        self.report({"INFO"}, f"semtwin rig built from {os.path.basename(path)}")
        return {"FINISHED"}


class _NeedsRig:
    @classmethod
    def poll(cls, context):
        return rig_module.find_rig(context.scene) is not None


class SEMTWIN_OT_home(_NeedsRig, bpy.types.Operator):
    """Move every joint to its home value"""

    bl_idname = "semtwin.home"
    bl_label = "Home"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        rig = rig_module.find_rig(context.scene)
        _, kin = rig_module.setup_of(rig)
        rig_module.set_joints(rig, kin.home())
        return {"FINISHED"}


class SEMTWIN_OT_set_joints(_NeedsRig, bpy.types.Operator):
    """Set joint values, e.g. "stage.x=12.5, stage.tilt=10" (mm, degrees)"""

    bl_idname = "semtwin.set_joints"
    bl_label = "Set joints"
    bl_options = {"REGISTER", "UNDO"}

    values: StringProperty(name="Values", default="")

    def execute(self, context):
        from ..joint_args import parse_joint_assignments

        try:
            rig_module.set_joints(rig_module.find_rig(context.scene), parse_joint_assignments(self.values))
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}


class SEMTWIN_OT_render_ir(_NeedsRig, bpy.types.Operator):
    """Render the virtual IR camera (Cycles) to a grey image, with the mapping passes"""

    bl_idname = "semtwin.render_ir"
    bl_label = "Render IR view"

    filepath: StringProperty(name="Output", subtype="FILE_PATH", default="//semtwin_ir.png")
    samples: IntProperty(name="Samples", default=render.DEFAULT_SAMPLES, min=1, max=4096)

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        if path.startswith("//") or not os.path.isabs(path):
            path = os.path.join(bpy.app.tempdir or "/tmp", "semtwin_ir.png")
        try:
            result = render.render_ir(path, context.scene, passes=("index", "position", "depth"), samples=self.samples)
        except (ValueError, OSError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"IR view: {result['image']} ({result['seconds']:.1f} s)")
        return {"FINISHED"}


class SEMTWIN_OT_look_through_ir_camera(_NeedsRig, bpy.types.Operator):
    """Look through the virtual IR camera in this viewport"""

    bl_idname = "semtwin.look_through_ir_camera"
    bl_label = "IR camera view"

    def execute(self, context):
        setup, _ = rig_module.setup_of(rig_module.find_rig(context.scene))
        context.scene.camera = context.scene.objects["camera:" + setup.camera.name]
        if context.area and context.area.type == "VIEW_3D":
            context.area.spaces.active.region_3d.view_perspective = "CAMERA"
        return {"FINISHED"}


CLASSES = (SEMTWIN_OT_build_rig, SEMTWIN_OT_home, SEMTWIN_OT_set_joints, SEMTWIN_OT_render_ir,
           SEMTWIN_OT_look_through_ir_camera)


def register():
    bpy.types.Scene.semtwin_setup_path = StringProperty(
        name="Set-up", subtype="FILE_PATH", description="Set-up description (JSON) the rig is built from")
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    from . import limits_handler

    limits_handler.register()


def unregister():
    from . import limits_handler

    limits_handler.unregister()
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.semtwin_setup_path


