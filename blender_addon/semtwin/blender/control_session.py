"""Control in Blender: the operator puts the rig where the stage should be, *Go* makes that
the set-point (a wire ghost of the rig stays there), and the closed-loop controller
(semtwin.Station, C++) drives the actuators on a worker thread while the rig shows the stage as the
camera measures it. The panel and operators (control_ui.py) are thin wrappers over this module;
tick() applies the loop's state to the rig from a timer on Blender's main thread."""

import threading

import bpy

from .. import control
from . import rig as rig_module

GHOST_COLLECTION = "semtwin set-point"
GHOST_PREFIX = "ghost:"
# Bodies fixed to the chamber do not move with a set-point: no ghost for them.
FIXED_ROLES = {"chamber", "column", "detector", "camera"}


class ControlSession:
    """Armed control of one rig's station. arm() raises ValueError for a rig whose set-up has no
    actuators; the station itself (its first reference, the camera registered at the rig's
    configuration) is made on a thread, ready once `ready` is True or `error` says why not."""

    def __init__(self, scene, plant="sim", log_path="", **options):
        self.scene = scene
        self.rig = rig_module.find_rig(scene)
        if self.rig is None:
            raise ValueError("build the rig first: there is no semtwin rig in this scene")
        self.setup, self.kin = rig_module.setup_of(self.rig)
        if not self.setup.actuators:
            raise ValueError(f"the set-up {self.setup.name!r} declares no actuators: nothing to control "
                             "(use a motorised set-up, e.g. scenes/hitachi_s4500_motorised.json)")
        self.plant = plant
        self.station = None
        self.error = None
        self.result = None       # the last set-point's result
        self.results = []
        self.setpoint = None
        self._worker = None
        start = rig_module.joint_values(self.rig)
        self._maker = threading.Thread(target=self._make, args=(start, plant, log_path, options), daemon=True)
        self._maker.start()

    def _make(self, start, plant, log_path, options):
        try:
            self.station = control.open_station(self.rig[rig_module.SETUP_PATH], plant=plant, start=start,
                                                log_path=log_path, **options)
        except Exception as error:  # shown by the panel
            self.error = str(error)

    @property
    def ready(self):
        return self.station is not None

    @property
    def busy(self):
        return self._worker is not None and self._worker.is_alive()

    def wait_ready(self, timeout_s=None):
        self._maker.join(timeout_s)
        return self.ready

    def go(self, values=None):
        """The rig's joints (or `values`) as the set-point: the ghost goes there, the loop starts."""
        if not self.ready:
            raise ValueError(self.error or "the station is still being made (its first reference)")
        if self.busy:
            raise ValueError("the loop is still moving to the last set-point")
        if self.station.emergency:
            raise ValueError("emergency stop engaged: reset it first")
        actuated = set(control.actuated_joints(self.station))
        values = dict(values if values is not None else rig_module.joint_values(self.rig))
        self.setpoint = {j: v for j, v in values.items() if j in actuated}
        show_ghost(self.scene, self.rig, values)
        self._worker = threading.Thread(target=self._run, args=(dict(self.setpoint),), daemon=True)
        self._worker.start()

    def _run(self, setpoint):
        try:
            r = self.station.go_to(setpoint)
        except Exception as error:
            r = {"status": "stopped", "reason": f"error: {error}"}
        self.result = r
        self.results.append(r)

    def wait(self, timeout_s=None):
        if self._worker is not None:
            self._worker.join(timeout_s)
        return not self.busy

    def emergency_stop(self):
        if self.station is not None:
            self.station.emergency_stop()

    def reset_emergency(self):
        if self.station is not None and not self.busy:
            self.station.reset_emergency()

    def state(self):
        if self.station is None:
            return {"phase": "arming" if self.error is None else "stopped",
                    "message": self.error or "rendering the first reference, registering the camera",
                    "error": None, "goal": None, "estimate": None}
        return self.station.state()

    def tick(self):
        """The rig to the stage as measured (the operator's handle again once the loop is idle)."""
        if self.station is None:
            return
        s = self.station.state()
        if self.busy or self._applied is not self.result:
            estimate = s["estimate"]
            if estimate:
                for name, value in estimate.items():
                    self.rig[name] = value
                self.rig.update_tag()
            self._applied = self.result

    _applied = None

    def log_tail(self, lines=8):
        return self.station.log_tail(lines) if self.station is not None else []

    def status_lines(self):
        """(text, icon) lines for the panel: the loop's phase, each actuated joint's error, the
        last result."""
        s = self.state()
        phase = s["phase"]
        icon = {"moving": "PLAY", "settling": "TIME", "settled": "CHECKMARK", "stopped": "CANCEL",
                "arming": "TIME", "planning": "TIME", "idle": "PAUSE"}.get(phase, "INFO")
        lines = [(f"{phase}" + (f": {s['message']}" if s["message"] else ""), "ERROR" if phase == "stopped" else icon)]
        if self.station is not None and self.station.emergency:
            lines.append(("EMERGENCY STOP engaged", "ERROR"))
        if s["error"]:
            for name in self.station.closed_loop_joints:
                unit = "deg" if self._unit(name) == "deg" else "um"
                value = s["error"][name] * (1 if unit == "deg" else 1000.0)
                lines.append((f"{name}: error {value:+.4f} {unit}" if unit == "deg" else f"{name}: error {value:+.1f} {unit}",
                              "DOT"))
        if self.result is not None:
            r = self.result
            lines.append((f"last: {r['status']}" + (f" ({r['reason']})" if r.get("reason") else "")
                          + (f", {r['steps']} steps, {r['frames']} frames" if "steps" in r else ""), "INFO"))
        return lines

    def _unit(self, name):
        return next(j.unit for j in self.setup.joints if j.name == name)

    def disarm(self, timeout_s=5.0):
        if self.busy:
            self.emergency_stop()
            self.wait(timeout_s)
        hide_ghost(self.scene)


_session = None


def current():
    return _session


def arm(scene, plant="sim", log_path="", **options):
    global _session
    if _session is not None:
        raise ValueError("control is already armed: disarm it first")
    _session = ControlSession(scene, plant=plant, log_path=log_path, **options)
    return _session


def disarm():
    global _session
    session, _session = _session, None
    if session is not None:
        session.disarm()
    return session


def show_ghost(scene, rig, values):
    """Wire copies of the rig's moving bodies posed at `values`: the set-point, where the stage
    is going."""
    setup, kin = rig_module.setup_of(rig)
    poses = kin.forward(kin.validate(values))
    collection = bpy.data.collections.get(GHOST_COLLECTION)
    if collection is None:
        collection = bpy.data.collections.new(GHOST_COLLECTION)
        scene.collection.children.link(collection)
    collection.hide_render = True
    from mathutils import Matrix

    for body in setup.bodies:
        if body.role in FIXED_ROLES or not body.shapes:
            continue
        source = scene.objects.get("body:" + body.name)
        if source is None:
            continue
        ghost = bpy.data.objects.get(GHOST_PREFIX + body.name)
        if ghost is None:
            ghost = bpy.data.objects.new(GHOST_PREFIX + body.name, source.data)
            ghost.display_type = "WIRE"
            ghost.hide_render = True
            ghost.hide_select = True
            ghost.color = (0.2, 0.8, 1.0, 1.0)
            ghost["semtwin_ghost"] = body.name
            collection.objects.link(ghost)
        ghost.hide_viewport = False
        ghost.matrix_world = rig.matrix_world @ Matrix(poses[body.name].tolist())
    return collection


def hide_ghost(scene):
    collection = bpy.data.collections.get(GHOST_COLLECTION)
    if collection is not None:
        for obj in collection.objects:
            obj.hide_viewport = True


def ghost_matrix(body):
    obj = bpy.data.objects.get(GHOST_PREFIX + body)
    return None if obj is None else obj.matrix_world.copy()
