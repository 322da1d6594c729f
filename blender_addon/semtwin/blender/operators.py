"""Operators: thin wrappers over rig and render functions, errors reported, never raised into Blender."""

import os

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from . import follow, render
from . import rig as rig_module
from .panels import NeedsRig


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
            _remove_factory_objects()
            rig_module.build_rig(path, context.scene)
        except (ValueError, OSError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        context.scene.semtwin_setup_path = path
        from . import viewport

        viewport.show_rig(context)
        self.report({"INFO"}, f"semtwin rig built from {os.path.basename(path)}")
        return {"FINISHED"}


def _remove_factory_objects():
    """A new file's cube, light and camera have no place in the chamber (the cube would sit on the
    beam axis): removed when they are still the factory's own, anything else is left alone."""
    for name in ("Cube", "Light", "Camera"):
        obj = bpy.data.objects.get(name)
        if obj is not None and obj.data is not None and obj.data.name == name and obj.data.users == 1:
            bpy.data.objects.remove(obj, do_unlink=True)


class SEMTWIN_OT_home(NeedsRig, bpy.types.Operator):
    """Move every joint to its home value"""

    bl_idname = "semtwin.home"
    bl_label = "Home"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        rig = rig_module.find_rig(context.scene)
        _, kin = rig_module.setup_of(rig)
        rig_module.set_joints(rig, kin.home())
        return {"FINISHED"}


class SEMTWIN_OT_set_joints(NeedsRig, bpy.types.Operator):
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


class SEMTWIN_OT_render_ir(NeedsRig, bpy.types.Operator):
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


class SEMTWIN_OT_look_through_ir_camera(NeedsRig, bpy.types.Operator):
    """Look through the virtual IR camera in this viewport"""

    bl_idname = "semtwin.look_through_ir_camera"
    bl_label = "IR camera view"

    def execute(self, context):
        setup, _ = rig_module.setup_of(rig_module.find_rig(context.scene))
        context.scene.camera = context.scene.objects["camera:" + setup.camera.name]
        if context.area and context.area.type == "VIEW_3D":
            context.area.spaces.active.region_3d.view_perspective = "CAMERA"
        return {"FINISHED"}


class SemtwinFollowSettings(bpy.types.PropertyGroup):
    source: StringProperty(name="Source", default="0",
                           description="A device number (0), /dev/videoN, a video file, an image folder or a "
                                       "GStreamer pipeline")
    rate: EnumProperty(name="Replay rate", default="CAMERA",
                       items=(("SOURCE", "Source's own", "A video's own frame rate (else the camera's)"),
                              ("CAMERA", "Camera rate", "The set-up's camera rate"),
                              ("FAST", "As fast as possible", "Every frame as soon as the last is mapped"),
                              ("CUSTOM", "Custom", "Frames per second below")),
                       description="How recordings (files, folders) are replayed; live devices deliver at their own")
    rate_hz: FloatProperty(name="Frames per second", default=25.0, min=0.1, max=1000.0)
    record: BoolProperty(name="Record", default=False,
                         description="Keyframe every mapped frame on the rig, at its arrival time")
    smooth: BoolProperty(name="Motion filter", default=True,
                         description="Smooth the mapped joints over frames (a Kalman filter on the stage)")
    register: BoolProperty(name="Register at start", default=False,
                           description="The stage stands where the rig shows now (e.g. home, read on its scales) "
                                       "for the first frames: they register the camera, removing the twin's bias")
    register_frames: IntProperty(name="Frames", default=25, min=1, max=1000,
                                 description="How many frames at rest register the camera (their mean is taken)")

    def rate_value(self):
        return {"SOURCE": "source", "CAMERA": "camera", "FAST": "fast"}.get(self.rate, self.rate_hz)


class SEMTWIN_OT_follow_start(NeedsRig, bpy.types.Operator):
    """Follow the camera: the rig moves with every mapped frame (Esc or Stop ends it)"""

    bl_idname = "semtwin.follow_start"
    bl_label = "Start following"

    TICK_S = 0.02  # 50 Hz: the rig shows the newest result at the camera's rate

    _timer = None

    @classmethod
    def poll(cls, context):
        return super().poll(context) and follow.current() is None

    def execute(self, context):
        settings = context.scene.semtwin_follow
        source = bpy.path.abspath(settings.source) if settings.source.startswith("//") else settings.source
        try:
            follow.start(context.scene, source, rate=settings.rate_value(), record=settings.record,
                         smooth=settings.smooth, register_frames=settings.register_frames if settings.register else 0)
        except (ValueError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            print("semtwin:", error)
            return {"CANCELLED"}
        self._timer = context.window_manager.event_timer_add(self.TICK_S, window=context.window)
        context.window_manager.modal_handler_add(self)
        self.report({"INFO"}, f"following {source}")
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        session = follow.current()
        if session is None:  # stopped by the Stop button
            return self._finish(context, "CANCELLED")
        if event.type == "ESC":
            follow.stop()
            self.report({"INFO"}, "following stopped (Esc)")
            return self._finish(context, "CANCELLED")
        if event.type == "TIMER":
            going = session.tick()
            self._draw(context, session)
            if not going:
                follow.stop()
                stats = session.stats
                message = session.error or stats["source_error"] or "the source ended"
                self.report({"WARNING"} if (session.error or stats["source_error"]) else {"INFO"},
                            f"following stopped: {message} ({stats['mapped']} frames mapped)")
                print(f"semtwin: following stopped: {message}")
                return self._finish(context, "FINISHED")
        return {"PASS_THROUGH"}

    # Drawing is what costs the main thread (a software-rendered window takes 100 ms and more):
    # the rig's properties take every result, the views are drawn when there is something new,
    # and less often when drawing was slow, so that the timer keeps its rate.
    _drawn_at = 0.0
    _draw_period = 0.0

    def _draw(self, context, session):
        import time

        now = time.perf_counter()
        if len(session.ticks) > 1 and self._drawn_at:
            gap = session.ticks[-1] - session.ticks[-2]
            slow = gap > 2 * self.TICK_S and session.ticks[-2] >= self._drawn_at
            self._draw_period = min(0.5, max(self._draw_period, 2 * gap)) if slow else max(0.0, self._draw_period - 0.01)
        if not session.changed or now - self._drawn_at < self._draw_period:
            return
        self._drawn_at = now
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D" or (area.type == "IMAGE_EDITOR" and session.image_changed):
                area.tag_redraw()

    def _finish(self, context, result):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        return {result}


class SEMTWIN_OT_follow_stop(bpy.types.Operator):
    """Stop following; the rig keeps its last good state"""

    bl_idname = "semtwin.follow_stop"
    bl_label = "Stop"

    @classmethod
    def poll(cls, context):
        return follow.current() is not None

    def execute(self, context):
        session = follow.stop()
        if session is not None and session.record:
            self.report({"INFO"}, f"recorded {session.recorded} keyframes (frames {context.scene.frame_start}-"
                                  f"{context.scene.frame_end})")
        return {"FINISHED"}


class SEMTWIN_OT_show_live_image(bpy.types.Operator):
    """Show the captured frame with the twin's marker over it in an Image Editor (a new window if none)"""

    bl_idname = "semtwin.show_live_image"
    bl_label = "Show live picture"

    def execute(self, context):
        rig = rig_module.find_rig(context.scene)
        if rig is None:
            self.report({"WARNING"}, "build the rig first")
            return {"CANCELLED"}
        setup, _ = rig_module.setup_of(rig)
        image = follow.live_image(setup.camera.width, setup.camera.height)  # black until a frame is mapped
        for area in context.screen.areas:
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = image
                _fit_image_once_drawn(context.window, context.screen, area)
                return {"FINISHED"}
        # No Image Editor in this screen: split the largest 3D viewport.
        views = [a for a in context.screen.areas if a.type == "VIEW_3D"]
        if not views:
            self.report({"WARNING"}, "no 3D viewport to split for the picture")
            return {"CANCELLED"}
        area = max(views, key=lambda a: a.width * a.height)
        with context.temp_override(area=area):
            bpy.ops.screen.area_split(direction="VERTICAL", factor=0.5)
        new = [a for a in context.screen.areas if a.type == "VIEW_3D" and a != area and a.x > area.x - 1]
        target = max(new, key=lambda a: a.x) if new else area
        target.type = "IMAGE_EDITOR"
        target.spaces.active.image = image
        _fit_image_once_drawn(context.window, context.screen, target)
        return {"FINISHED"}


def _fit_image_once_drawn(window, screen, area):
    """Zooms the Image Editor so that the whole picture shows (its status text sits at the left
    edge), once the area has been laid out: a new area's region has no size before."""
    def fit():
        if area not in screen.areas[:] or area.type != "IMAGE_EDITOR":
            return None
        region = next((r for r in area.regions if r.type == "WINDOW"), None)
        if region is not None and region.width > 1:
            with bpy.context.temp_override(window=window, screen=screen, area=area, region=region):
                bpy.ops.image.view_all(fit_view=True)
        return None

    bpy.app.timers.register(fit, first_interval=0.2)


CLASSES = (SEMTWIN_OT_build_rig, SEMTWIN_OT_home, SEMTWIN_OT_set_joints, SEMTWIN_OT_render_ir,
           SEMTWIN_OT_look_through_ir_camera, SemtwinFollowSettings, SEMTWIN_OT_follow_start, SEMTWIN_OT_follow_stop,
           SEMTWIN_OT_show_live_image)


def register():
    bpy.types.Scene.semtwin_setup_path = StringProperty(
        name="Set-up", subtype="FILE_PATH", description="Set-up description (JSON) the rig is built from")
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.semtwin_follow = PointerProperty(type=SemtwinFollowSettings)
    from . import limits_handler

    limits_handler.register()


def unregister():
    from . import limits_handler

    limits_handler.unregister()
    follow.stop()
    del bpy.types.Scene.semtwin_follow
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.semtwin_setup_path


