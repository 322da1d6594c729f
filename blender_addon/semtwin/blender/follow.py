"""Follow camera: the rig moves with every frame the live engine maps, while Blender stays
responsive. The engine (semtwin.LiveEngine) captures, maps and renders its references on threads
of its own; this module only applies its newest result to the rig on a timer tick, records
keyframes, and keeps a picture of the frame with the twin's marker drawn over it. The operators
and the panel (operators.py, panels.py) are thin wrappers over FollowSession."""

import threading
import time

import bpy
import numpy as np

from .. import _native, debug_images, live
from . import rig as rig_module

LIVE_IMAGE = "semtwin live"
IMAGE_PERIOD_S = 0.2  # the live picture is redrawn at 5 Hz (about 20 ms each): the rig moves every tick
TIME_PROPERTY = "semtwin_time_s"  # keyframed with the joints when recording: the frame's arrival


class FollowSession:
    """One run of following a source. start() raises ValueError for a bad source or set-up;
    tick() never raises (a failure stops the session and says why in `error`)."""

    def __init__(self, scene, source, rate="camera", record=False, smooth=True, register_frames=0):
        self.scene = scene
        self.rig = rig_module.find_rig(scene)
        if self.rig is None:
            raise ValueError("build the rig first: there is no semtwin rig in this scene")
        if not source:
            raise ValueError("choose a source: a device number, /dev/videoN, a video file, an image folder or a pipeline")
        self.setup, self.kin = rig_module.setup_of(self.rig)
        self.solved = self.kin.joints_moving("marker")
        self.units = {j.name: j.unit for j in self.setup.joints}
        self.record, self.source = record, source
        start = {j: v for j, v in rig_module.joint_values(self.rig).items() if j in self.solved}
        _native.frame_source_info(source)  # refused at once, before the first reference is rendered
        # The engine renders its first reference when made: on a thread of its own (the GIL is
        # released meanwhile), so that Blender goes on drawing; tick() starts it once it is there.
        self.engine = None
        self._made = {}
        if not (isinstance(register_frames, int) and register_frames >= 0):
            raise ValueError(f"register_frames {register_frames!r}: a number of frames (0: no registration)")
        self.register_frames = register_frames
        self._maker = threading.Thread(target=self._make_engine, args=(start, rate, smooth), daemon=True)
        self._maker.start()
        self.started = time.perf_counter()
        self.last_sequence = 0
        self.latest = None
        self.flagged = []
        self.error = None
        self.ticks = []  # perf_counter of every tick: the main thread's responsiveness
        self.recorded = 0
        self.recording = []
        if self.rig.animation_data is not None and self.rig.animation_data.action is not None:
            # An earlier recording would drive the joints: it is kept (the action stays in the
            # file), but no longer assigned, so that the rig shows the camera.
            self.rig.animation_data.action.use_fake_user = True
            self.rig.animation_data.action = None
        self.image_at = 0.0
        self.frame_offset = scene.frame_current
        self.last_frame = None
        self.changed = False  # the last tick applied a new result: the views need drawing
        self.image_changed = False

    def _make_engine(self, start, rate, smooth):
        try:
            engine = live.open_engine(self.setup, start, rate, smooth=smooth)
            if self.register_frames:
                engine.register_at(start, self.register_frames)
            engine.start(self.source)
            self._made["engine"] = engine
        except Exception as error:  # reported by the next tick
            self._made["error"] = str(error)

    @property
    def running(self):
        return self.engine is None or self.engine.running

    def tick(self):
        """Applies the newest mapped frame to the rig (a lost frame moves nothing), records, and
        returns False once the source has ended."""
        now = time.perf_counter()
        self.ticks.append(now)
        if self.engine is None:
            if "error" in self._made:
                self.error = f"could not start: {self._made['error']}"
                self.stats = {"mapped": 0, "source_error": "", "dropped": 0}
                return False
            self.engine = self._made.get("engine")
            if self.engine is None:
                return True  # the first reference is still being rendered
        try:
            if self.record:
                for r in self.engine.drain():
                    self._keyframe(r)
            r = self.engine.latest(self.last_sequence)
            self.changed = r is not None
            if r is not None:
                self.last_sequence = r["sequence"]
                self.latest = r
                if r["status"] != "lost":
                    # What the camera saw is written as it is; a collision is flagged, never hidden.
                    rig_module.set_joints(self.rig, {j: r["joints"][j] for j in self.solved}, limit_motion=False)
                    self.flagged = rig_module.collisions(self.rig)
            self.image_changed = False
            if now - self.image_at >= IMAGE_PERIOD_S and self.latest is not None and self.changed:
                self.image_at = now
                self._update_image()
                self.image_changed = True
        except Exception as error:  # a timer must never take Blender down
            self.error = f"following stopped: {error}"
            self.stop()
            return False
        return self.engine.running

    def _keyframe(self, r):
        """Kept until stop(): keys written while following would drive the rig's properties from
        the animation and override the newest frame."""
        if r["status"] == "lost":
            return
        self.recording.append((r["time_s"], [r["joints"][j] for j in self.solved]))
        self.recorded += 1

    def _write_recording(self):
        """The recording as a new action on the rig: each mapped joint and the arrival time keyed at
        the frame of its arrival (the scene's frame rate), so that it replays and saves with the .blend."""
        if not self.recording:
            return
        fps = self.scene.render.fps / self.scene.render.fps_base
        times = np.array([t for t, _ in self.recording])
        values = np.array([v for _, v in self.recording])
        frames = self.frame_offset + times * fps
        self.rig[TIME_PROPERTY] = float(times[-1])
        data = self.rig.animation_data or self.rig.animation_data_create()
        data.action = bpy.data.actions.new("semtwin recording")
        for k, name in enumerate((*self.solved, TIME_PROPERTY)):
            curve = data.action.fcurves.new(f'["{name}"]')
            column = times if name == TIME_PROPERTY else values[:, k]
            curve.keyframe_points.add(len(frames))
            curve.keyframe_points.foreach_set("co", np.column_stack([frames, column]).ravel())
            for point in curve.keyframe_points:
                point.interpolation = "LINEAR"
            curve.update()
        self.last_frame = int(np.ceil(frames[-1]))
        self.scene.frame_start, self.scene.frame_end = self.frame_offset, max(self.last_frame, self.frame_offset)
        self.scene.frame_set(self.last_frame)  # where the twin is now: the recording's end

    def _update_image(self):
        """The newest mapped frame with the twin's marker at its newest estimate drawn over it."""
        r = self.latest
        w, h = self.setup.camera.width, self.setup.camera.height
        frame = self.last_frame_image(r)
        lines = [f"{r['status']}  {r['reprojection_px']:.2f} px" if r["status"] != "lost" else "lost",
                 (r["message"] or "")[:60]]
        import cv2

        bgr = debug_images.outline_overlay(frame, r["outline_px"], r["status"], lines)
        # Blender's images start at the bottom row, in RGBA floats; done by OpenCV on contiguous
        # buffers (numpy's strided flip cost more than everything else in a tick).
        rgba = cv2.cvtColor(cv2.flip(bgr, 0), cv2.COLOR_BGR2RGBA)
        if getattr(self, "_pixels", None) is None or self._pixels.shape != rgba.shape:
            self._pixels = np.empty(rgba.shape, np.float32)
        np.multiply(rgba, 1 / 255.0, out=self._pixels, casting="unsafe")
        image = live_image(w, h)
        image.pixels.foreach_set(self._pixels.ravel())
        image.update()

    def last_frame_image(self, r):
        frame = self.engine.latest_frame()
        if frame is None:
            frame = np.zeros((self.setup.camera.height, self.setup.camera.width), np.uint8)
        return frame

    def stop(self):
        """Ends following. The engine's threads are joined on a thread of its own (a reference
        being rendered takes up to a second to finish), so Blender does not wait for them."""
        self.ended_at = time.perf_counter()
        if self.engine is None:
            self._maker.join()
            self.engine = self._made.get("engine")
        if self.engine is None:
            return
        engine = self.engine
        # Frames already mapped are kept; what the source still delivers is not waited for, nor a
        # reference still being rendered (the reference pull's are, in the first seconds).
        threading.Thread(target=engine.stop, daemon=True).start()
        if self.record:
            for r in engine.drain():
                self._keyframe(r)
            self._write_recording()
        self.stats = engine.stats()

    def status_lines(self):
        """What the panel shows: status and reason, reprojection, rate, latency, drops, 1 sigma."""
        if self.engine is None:
            return [(self.error, "ERROR")] if self.error else [("rendering the first reference...", "TIME")]
        stats = self.engine.stats()
        lines = []
        r = self.latest
        if r is None:
            lines.append(("waiting for the first frame", "TIME"))
        else:
            icon = {"tracked": "CHECKMARK", "low_confidence": "QUESTION", "lost": "ERROR"}[r["status"]]
            lines.append((r["status"].replace("_", " "), icon))
            for part in (r["message"] or "").split(", "):
                if part:
                    lines.append((part, "BLANK1"))
            if r["status"] != "lost":
                lines.append((f"{r['reprojection_px']:.2f} px, {r['inliers']} inliers", "NONE"))
        lines.append((f"{stats['rate_hz']:.1f} Hz, latency {stats['latency_p50_ms']:.0f} ms", "NONE"))
        lines.append((f"  (p99 {stats['latency_p99_ms']:.0f} ms)", "BLANK1"))
        if self.register_frames:
            if stats["registered"]:
                dz = 1000 * stats["registration_offset_mm"][2]
                lines.append((f"registered: {dz:+.0f} um in depth", "CHECKMARK"))
            else:
                lines.append((f"registering: {stats['registration_frames_left']} frames to go", "TIME"))
        lines.append((f"{stats['mapped']} mapped, {stats['dropped']} dropped", "NONE"))
        lines.append((f"{stats['lost']} lost, {stats['references']} references", "BLANK1"))
        if r is not None and r["status"] != "lost":
            for j in self.solved:
                unit = self.units.get(j, "")
                lines.append((f"{j} {r['joints'][j]:.3f} ± {r['sigma'][j]:.3f} {unit}", "NONE"))
        for a, b, depth in self.flagged[:3]:
            lines.append((f"flagged: {a} {depth:.3f} mm into {b}", "ERROR"))
        if stats["source_error"]:
            lines.append((stats["source_error"], "ERROR"))
        if self.error:
            lines.append((self.error, "ERROR"))
        if self.record:
            lines.append((f"recording: {self.recorded} keyframes", "REC"))
        # The box keeps its size from Start on: a panel that grows under the operator's eyes makes
        # Blender slide the panels below it, and for a moment draws this box over them.
        lines += [("", "BLANK1")] * (self._reserved_lines() - len(lines))
        return lines

    def _reserved_lines(self):
        """The lines of a tracked frame with a one-part reason: status, reason, reprojection, rate
        and p99, registration, mapped and lost, one per joint, recording."""
        return 7 + bool(self.register_frames) + len(self.solved) + bool(self.record)

    def largest_tick_gap_s(self):
        gaps = np.diff(self.ticks) if len(self.ticks) > 1 else np.array([0.0])
        return float(gaps.max())


def live_image(width, height):
    """The Image Editor's live picture (made black if it is not there yet)."""
    image = bpy.data.images.get(LIVE_IMAGE)
    if image is None or tuple(image.size) != (width, height):
        if image is not None:
            bpy.data.images.remove(image)
        # A float image: its pixels are set as they are, where a byte image converts each.
        image = bpy.data.images.new(LIVE_IMAGE, width, height, alpha=False, float_buffer=True)
    return image


_current = {"session": None, "last": None}


def current():
    """The running session, or None."""
    return _current["session"]


def last():
    """The last session, running or stopped (its figures stay for the panel)."""
    return _current["last"]


def start(scene, source, rate="camera", record=False, smooth=True, register_frames=0):
    if _current["session"] is not None:
        raise ValueError("already following: stop first")
    session = FollowSession(scene, source, rate=rate, record=record, smooth=smooth, register_frames=register_frames)
    _current["session"] = _current["last"] = session
    return session


def stop():
    session = _current["session"]
    _current["session"] = None
    if session is not None:
        session.stop()
    return session
