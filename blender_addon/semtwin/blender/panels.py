"""The semtwin tab in the 3D viewport's sidebar: set-up, joints with units and limits, camera."""

import bpy

from . import rig as rig_module
from .limits_handler import last_error, proximity_warnings


class SidebarPanel:
    """Where the semtwin tab's panels stand: the 3D viewport's sidebar (a mix-in before
    bpy.types.Panel)."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "semtwin"


class SubPanel(SidebarPanel):
    """A sub-panel of the semtwin tab (the other modules' panels too: control_ui, calibration_ui)."""

    bl_parent_id = "SEMTWIN_PT_main"


class NeedsRig:
    """Panels and operators available once the scene holds a rig (a mix-in)."""

    @classmethod
    def poll(cls, context):
        return rig_module.find_rig(context.scene) is not None


class RigPanel(NeedsRig, SubPanel):
    """A sub-panel shown once the scene holds a rig."""


class SEMTWIN_PT_main(SidebarPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_main"
    bl_label = "semtwin"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        layout.prop(scene, "semtwin_setup_path", text="Set-up")
        layout.operator("semtwin.build_rig", icon="FILE_REFRESH")
        rig = rig_module.find_rig(scene)
        if rig is None:
            layout.label(text="No rig in this scene yet", icon="INFO")
            return
        error = last_error()
        if error:
            box = layout.box()
            box.alert = True
            box.label(text=error, icon="ERROR")


class SEMTWIN_PT_joints(RigPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_joints"
    bl_label = "Joints"

    def draw(self, context):
        layout = self.layout
        rig = rig_module.find_rig(context.scene)
        setup, _ = rig_module.setup_of(rig)
        row = layout.row(align=True)
        row.operator("semtwin.home", icon="HOME")
        row.operator("semtwin.set_joints", text="Type values")
        group = None
        for joint in setup.joints:
            if not joint.movable:
                continue
            assembly = joint.name.split(".")[0]
            if assembly != group:
                group = assembly
                col = layout.box().column(align=True)
                col.label(text=assembly)
            suffix = " °" if joint.unit == "deg" else ""
            col.prop(rig, f'["{joint.name}"]', text=joint.name.split(".", 1)[1] + suffix)


class SEMTWIN_PT_camera(RigPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_camera"
    bl_label = "Virtual IR camera"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        setup, _ = rig_module.setup_of(rig_module.find_rig(context.scene))
        cam = setup.camera
        K = cam.K
        col = layout.column(align=True)
        col.label(text=f"{cam.width} x {cam.height} px, f = {cam.focal_length_mm:g} mm, {cam.frame_rate_hz:g} Hz")
        col.label(text=f"fx {K[0][0]:.2f}  fy {K[1][1]:.2f} px")
        col.label(text=f"cx {K[0][2]:.2f}  cy {K[1][2]:.2f} px")
        row = layout.row(align=True)
        row.operator("semtwin.look_through_ir_camera", icon="CAMERA_DATA")
        row.operator("semtwin.render_ir", icon="RENDER_STILL")


class SEMTWIN_PT_sensors(RigPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_sensors"
    bl_label = "Virtual sensors"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        rig = rig_module.find_rig(scene)
        warnings = proximity_warnings()
        box = layout.box()
        box.label(text="Proximity" if warnings else "No body near another", icon="ERROR" if warnings else "CHECKMARK")
        for w in warnings[:12]:
            row = box.row()
            row.alert = w.distance_mm <= 0
            what = "touching" if w.distance_mm <= 0 else f"{w.distance_mm:.3f} mm (< {w.warning_distance_mm:g})"
            row.label(text=f"{w.body_a} - {w.body_b}: {what}")
        stopped = rig_module.last_motion.get("stopped_by")
        if stopped:
            layout.label(text=f"Last move stopped: {stopped[0]} / {stopped[1]}", icon="CANCEL")
        col = layout.column(align=True)
        col.label(text="Distance readout (frame or body names)")
        col.prop(scene, "semtwin_measure_a", text="From")
        col.prop(scene, "semtwin_measure_b", text="To")
        if scene.semtwin_measure_a and scene.semtwin_measure_b:
            try:
                m = rig_module.collision_world_of(rig).measure(scene.semtwin_measure_a, scene.semtwin_measure_b,
                                                                rig_module.joint_values(rig))
                col.label(text=f"{m.distance_mm:.4f} mm", icon="DRIVER_DISTANCE")
            except ValueError as error:
                col.label(text=str(error), icon="ERROR")


class SEMTWIN_PT_follow(RigPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_follow"
    bl_label = "Follow camera"

    def draw(self, context):
        from . import follow

        layout = self.layout
        settings = context.scene.semtwin_follow
        session = follow.current()
        col = layout.column()
        col.enabled = session is None
        col.prop(settings, "source")
        row = col.row(align=True)
        row.prop(settings, "rate", text="Replay")
        if settings.rate == "CUSTOM":
            row.prop(settings, "rate_hz", text="Hz")
        row = col.row(align=True)
        row.prop(settings, "record")
        row.prop(settings, "smooth")
        row = col.row(align=True)
        row.prop(settings, "register")
        sub = row.row(align=True)
        sub.enabled = settings.register
        sub.prop(settings, "register_frames", text="")
        row = layout.row(align=True)
        row.scale_y = 1.3
        if session is None:
            row.operator("semtwin.follow_start", icon="PLAY")
        else:
            row.operator("semtwin.follow_stop", icon="PAUSE")
        row.operator("semtwin.show_live_image", text="", icon="IMAGE_DATA")
        shown = session or follow.last()
        if shown is None:
            return
        box = layout.box()
        col = box.column(align=True)
        for text, icon in shown.status_lines():
            line = col.row()
            line.alert = icon == "ERROR"
            line.label(text=text, icon=icon)


# The order they show in: following the camera first, what a session is about.
CLASSES = (SEMTWIN_PT_main, SEMTWIN_PT_follow, SEMTWIN_PT_joints, SEMTWIN_PT_camera, SEMTWIN_PT_sensors)


def register():
    from bpy.props import StringProperty

    bpy.types.Scene.semtwin_measure_a = StringProperty(name="From", default="left.tip",
                                                       description="A frame (left.tip) or body (marker)")
    bpy.types.Scene.semtwin_measure_b = StringProperty(name="To", default="body:marker",
                                                       description="A frame (right.tip) or a body (body:column)")
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.semtwin_measure_a
    del bpy.types.Scene.semtwin_measure_b
