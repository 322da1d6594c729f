"""The Control panel and its operators: arm / disarm, Go (the rig's joints as the
set-point), the emergency stop, reset, the loop's state, per-joint error and the log. Thin
wrappers over control_session; a timer on the main thread moves the rig with the loop."""

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from . import control_session
from . import rig as rig_module
from .panels import RigPanel

TICK_S = 0.1


class SemtwinControlSettings(bpy.types.PropertyGroup):
    plant: StringProperty(name="Plant", default="sim",
                          description="sim or sim:SEED (the simulated plant), tcp:HOST:PORT or serial:PATH[:BAUD] "
                                      "(a controller speaking docs/control.md's protocol)")
    camera: StringProperty(name="Camera", default="",
                           description="A real station's camera (a device, a pipeline); the simulated plant has its own")
    log_path: StringProperty(name="Log", default="//control.log", subtype="FILE_PATH",
                             description="Every command and measurement, timestamped")
    tolerance_um: FloatProperty(name="Tolerance (um)", default=4.0, min=0.1, max=1000.0)
    tolerance_deg: FloatProperty(name="Tolerance (deg)", default=0.02, min=0.001, max=10.0)
    settle_frames: IntProperty(name="Still frames", default=32, min=1, max=256,
                               description="Frames averaged for each measurement at rest")
    fast_renders: BoolProperty(name="Fast simulated camera", default=False,
                               description="The simulated plant's camera renders coarser frames (quicker, less precise)")
    speed_scale: FloatProperty(name="Drive speed x", default=1.0, min=0.1, max=100.0,
                               description="Every actuator's steps per second multiplied by this")


def _tick():
    session = control_session.current()
    if session is None:
        return None  # unregisters the timer
    session.tick()
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
    return TICK_S


class SEMTWIN_OT_control_arm(bpy.types.Operator):
    """Arm control: the station is made (the simulated plant or a real controller), its camera registered where the rig is"""

    bl_idname = "semtwin.control_arm"
    bl_label = "Arm"

    @classmethod
    def poll(cls, context):
        return rig_module.find_rig(context.scene) is not None and control_session.current() is None

    def execute(self, context):
        s = context.scene.semtwin_control
        options = dict(tolerance_mm=s.tolerance_um / 1000.0, tolerance_deg=s.tolerance_deg, settle_frames=s.settle_frames,
                       speed_scale=s.speed_scale)
        if s.plant.startswith("sim"):
            options["fast_painter"] = s.fast_renders
        if s.camera:
            options["camera"] = s.camera
        try:
            control_session.arm(context.scene, plant=s.plant, log_path=bpy.path.abspath(s.log_path) if s.log_path else "",
                                **options)
        except (ValueError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if not bpy.app.timers.is_registered(_tick):
            bpy.app.timers.register(_tick, first_interval=TICK_S)
        self.report({"INFO"}, f"control armed on {s.plant}")
        return {"FINISHED"}


def _session_operator(name, label, doc, action, shown=lambda session: True, done=None, errors=()):
    """The operator semtwin.control_<name> on the armed session: available while shown(session),
    it calls action(session) and reports done (level, text); `errors` are reported and cancel it."""

    @classmethod
    def poll(cls, context):
        session = control_session.current()
        return session is not None and shown(session)

    def execute(self, context):
        try:
            action(control_session.current())
        except errors as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if done:
            self.report(*done)
        return {"FINISHED"}

    return type(f"SEMTWIN_OT_control_{name}", (bpy.types.Operator,),
                {"__doc__": doc, "bl_idname": f"semtwin.control_{name}", "bl_label": label, "poll": poll,
                 "execute": execute})


def _at_rest(session):
    return session.ready and not session.busy


SEMTWIN_OT_control_disarm = _session_operator(
    "disarm", "Disarm", "Disarm control (a moving stage is stopped first)",
    lambda session: control_session.disarm(), done=({"INFO"}, "control disarmed"))
SEMTWIN_OT_control_go = _session_operator(
    "go", "Go to set-point",
    "Drive the stage to where the rig is now: the set-point (its ghost stays there while the loop runs)",
    lambda session: session.go(), shown=_at_rest, errors=(ValueError, RuntimeError))
SEMTWIN_OT_control_emergency_stop = _session_operator(
    "emergency_stop", "EMERGENCY STOP", "Emergency stop: every actuator at once; set-points are refused until reset",
    lambda session: session.emergency_stop(), done=({"WARNING"}, "emergency stop"))
SEMTWIN_OT_control_reset = _session_operator(
    "reset", "Reset emergency stop", "Clear the emergency stop", lambda session: session.reset_emergency(),
    shown=lambda session: _at_rest(session) and session.station.emergency)


class SEMTWIN_PT_control(RigPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_control"
    bl_label = "Control"

    def draw(self, context):
        layout = self.layout
        s = context.scene.semtwin_control
        session = control_session.current()
        col = layout.column()
        col.enabled = session is None
        col.prop(s, "plant")
        col.prop(s, "camera")
        col.prop(s, "log_path")
        row = col.row(align=True)
        row.prop(s, "tolerance_um", text="um")
        row.prop(s, "tolerance_deg", text="deg")
        col.prop(s, "settle_frames")
        row = col.row(align=True)
        row.prop(s, "fast_renders")
        row.prop(s, "speed_scale")
        row = layout.row(align=True)
        row.scale_y = 1.3
        if session is None:
            row.operator("semtwin.control_arm", icon="PLAY")
            return
        row.operator("semtwin.control_go", icon="TRACKING_FORWARDS")
        row.operator("semtwin.control_disarm", icon="PAUSE")
        stop = layout.row()
        stop.alert = True
        stop.scale_y = 1.5
        stop.operator("semtwin.control_emergency_stop", icon="CANCEL")
        layout.operator("semtwin.control_reset", icon="LOOP_BACK")
        box = layout.box()
        col = box.column(align=True)
        for text, icon in session.status_lines():
            line = col.row()
            line.alert = icon == "ERROR"
            line.label(text=text, icon="ERROR" if icon == "ERROR" else icon)
        log = layout.box().column(align=True)
        log.label(text="Log", icon="TEXT")
        for line in session.log_tail(6):
            fields = line.split("\t")
            log.label(text=" ".join(fields[1:])[:90])


CLASSES = (SemtwinControlSettings, SEMTWIN_OT_control_arm, SEMTWIN_OT_control_disarm, SEMTWIN_OT_control_go,
           SEMTWIN_OT_control_emergency_stop, SEMTWIN_OT_control_reset, SEMTWIN_PT_control)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.semtwin_control = PointerProperty(type=SemtwinControlSettings)


def unregister():
    control_session.disarm()
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
    del bpy.types.Scene.semtwin_control
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
