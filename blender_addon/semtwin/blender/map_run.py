"""`semtwin map` inside Blender: the rig is built, its IR camera renders the reference map, the
frames are mapped and every good frame's joints are written into the rig (keyframed with
--save-blend). Lost frames leave the rig as it was."""

import json
import os
import tempfile

import bpy
import cv2
import numpy as np

from .. import _native, debug_images, frame_mapping, live, safe_writes
from .._native import SMALL_MARKER_HESSIAN_THRESHOLD
from ..registration import CameraRegistration
from . import render as render_module
from . import rig as rig_module


class TwinCamera:
    """The rig's IR camera as a renderer of (image, marker mask) at any configuration; the rig is
    put back where it was afterwards. With marker_only (the default) it renders just the box
    around the marker (the rest black): a reference needs nothing else, and at a tenth of the
    frame's pixels it affords ten times the samples, which is what decides the Monte Carlo noise
    left on the marker's edges (the photometric step's pixels). Renders are deterministic, so the
    last few are kept and a view asked for again is not rendered again: the render loop's
    quantised estimates can come back to one.

    camera(joints, take=k), k > 0, renders the same view with Monte Carlo seeds of its own (take
    0's are `seed`.., take k's seed + k * SEEDS_PER_TAKE..), for the render loop's settled takes
    (process_with_render_loop)."""

    # Seeds a take may use: a render uses one per light group and repeat (render_ir).
    SEEDS_PER_TAKE = 1000

    def __init__(self, rig, samples, directory, marker_only=True, noise_threshold=None, per_light=False, repeats=1,
                 seed=0):
        self.rig, self.samples, self.directory, self.count = rig, samples, directory, 0
        self.marker_only, self.noise_threshold, self.per_light = marker_only, noise_threshold, per_light
        if int(repeats) != repeats or repeats < 1:
            raise ValueError(f"repeats must be a whole number of at least 1, got {repeats!r}")
        self.repeats, self.seed = int(repeats), int(seed)
        self._kept = []  # (joint values, take), (image, mask); newest last

    KEPT = 8

    def __call__(self, joints, take=0):
        if int(take) != take or take < 0:
            raise ValueError(f"take must be a whole number of at least 0, got {take!r}")
        before = rig_module.joint_values(self.rig)
        try:
            rig_module.set_joints(self.rig, joints, limit_motion=False)
            key = (tuple(sorted((k, round(float(v), 9)) for k, v in rig_module.joint_values(self.rig).items())), int(take))
            for kept_key, view in self._kept:
                if kept_key == key:
                    return view
            groups = len(render_module._chamber_lights(bpy.context.scene)) if self.per_light else 1
            if max(groups, 1) * self.repeats > self.SEEDS_PER_TAKE:
                raise ValueError(f"{self.repeats} repeats of {groups} lights need more seeds than a take has")
            self.count += 1
            path = os.path.join(self.directory, f"virtual_{self.count:05d}.png")
            region = None
            if self.marker_only:
                setup, _ = rig_module.setup_of(self.rig)
                region = frame_mapping.marker_pixel_box(setup, rig_module.joint_values(self.rig))
            # 16 bits: 8-bit sRGB steps are ~0.004 of radiance on the cubes' faces, as much as the
            # Monte Carlo noise left at 1024 samples.
            out = render_module.render_ir(path, passes=("index",), samples=self.samples, region=region, bit_depth=16,
                                          noise_threshold=self.noise_threshold, per_light=self.per_light,
                                          repeats=self.repeats, seed=self.seed + int(take) * self.SEEDS_PER_TAKE)
            image = cv2.imread(out["image"], cv2.IMREAD_UNCHANGED)
            with open(out["sidecar"], encoding="utf-8") as f:
                sidecar = json.load(f)
            mask = frame_mapping.marker_mask_from_index_pass(out["passes"]["index"], sidecar)
            self._kept = self._kept[-(self.KEPT - 1):] + [(key, (image, mask))]
            return image, mask
        finally:
            rig_module.set_joints(self.rig, before, limit_motion=False)


# The reference is rendered again where the twin is once it has moved this far from it: SURF
# matches and the corners' patches are best between nearby views, and the photometric step needs
# the view's own shadows and shading (against a reference 2 degrees away, 0.4 degrees are lost).
REFERENCE_DRIFT_MM = 0.3
REFERENCE_DRIFT_DEG = 0.5


def run_map_live(setup_path, source, out_csv, save_blend=None, start=None, register=0, smooth=False, say=print,
                 keep_results=True):
    """`semtwin map` on the live engine: every frame mapped in order (lossless), references
    rendered natively where the twin has moved (no Cycles), the rig written and keyframed as
    run_map does. smooth: the motion filter, taking the frames as the camera's rate delivers them.
    register: the first `register` frames stand at the start configuration and register the camera
    (LiveEngine.register_at); the track holds the registered joints. keep_results=False returns no
    list (long runs: the CSV holds every frame)."""
    rig = rig_module.build_rig(setup_path)
    if start:
        rig_module.set_joints(rig, start)
    setup, kin = rig_module.setup_of(rig)
    start_joints = rig_module.joint_values(rig)
    solved = kin.joints_moving("marker")
    seen = {"frames": 0}

    def on_result(r):
        index = r["frame"]
        if r["status"] != "lost":
            rig_module.set_joints(rig, {j: r["joints"][j] for j in solved}, limit_motion=False)
            for a, b, depth in rig_module.collisions(rig):
                say(f"frame {index} ({r['name']}): flagged: the mapped configuration puts {a} {depth:.3f} mm into {b}")
            if save_blend:
                for j in solved:
                    rig.keyframe_insert(data_path=f'["{j}"]', frame=index + 1)
        elif r.get("message"):
            say(f"frame {index} ({r['name']}): lost: {r['message']}")
        seen["frames"] = index + 1

    try:
        results, _ = live.follow(setup_path, source, out_csv, rate="fast", start=start_joints, smooth=smooth,
                                 lossless=True, register_frames=int(register), on_result=on_result, say=say,
                                 keep_results=keep_results)
    finally:
        if save_blend:  # an interrupted run too: the keyframes so far
            save_keyframed_scene(save_blend, seen["frames"], say)
    return results


def save_keyframed_scene(path, last_frame, say):
    """The scene with the rig's keyframes, its frame range 1..last_frame. Blender writes a .blend
    under a temporary name and renames it over the old one: never half a file."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, max(1, last_frame)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(path), check_existing=False)
    say(f"scene with keyframes: {os.path.abspath(path)}")


def run_map(setup_path, source, out_csv, save_blend=None, debug_dir=None, start=None, max_renders=0,
            samples=256, average=1, noise_threshold=None, per_light=False, repeats=1, register=False, settled_takes=0,
            say=print):
    rig = rig_module.build_rig(setup_path)
    if start:
        rig_module.set_joints(rig, start)
    setup, kin = rig_module.setup_of(rig)
    work = tempfile.mkdtemp(prefix="semtwin_map_")
    camera = TwinCamera(rig, samples, work, noise_threshold=noise_threshold, per_light=per_light, repeats=repeats)
    reference_joints = rig_module.joint_values(rig)
    image, mask = camera(reference_joints)
    reference = _native.build_reference_map(setup, image, mask, reference_joints, SMALL_MARKER_HESSIAN_THRESHOLD)
    say(f"reference map: {reference.size} marker features (of {reference.detected}) at "
        + ", ".join(f"{k}={v:g}" for k, v in reference_joints.items() if k in kin.joints_moving("marker")))
    if debug_dir:
        os.makedirs(debug_dir, exist_ok=True)
        cv2.imwrite(os.path.join(debug_dir, "reference_map.png"), debug_images.reference_map(image, reference))
    # Cycles references: the set-up's curve, not the fitted response exponent. Measured on the
    # Cycles frames of tests/blender/test_mapping, a 0.5 mm move found again by global matching
    # after four lost frames mapped 0.68 mm off with it, 0.47 mm without (0.23 mm without the losses).
    mapper = _native.FrameMapper(setup, reference, reference_joints,
                                 hessian_threshold=SMALL_MARKER_HESSIAN_THRESHOLD, response_exponent=False)
    state = {"reference_joints": reference_joints, "renders": 1}
    solved = mapper.solved_joints
    writer = frame_mapping.TrackWriter(out_csv, solved)
    progress = frame_mapping.Progress()

    def on_result(index, name, frame, result):
        if register and result["status"] != "lost":
            # The first good frame is at the start configuration (the operator says so): it
            # registers the camera, and every good frame's joints are corrected by it.
            if "registration" not in state:
                state["registration"] = CameraRegistration.at_known_configuration(
                    kin, reference_joints, result["camera_from_marker"])
                dx, dy, dz = state["registration"].offset_mm * 1000
                say(f"frame {index} ({name}): camera registered at the start configuration: the correction "
                    f"moves the marker ({dx:+.1f}, {dy:+.1f}, {dz:+.1f}) um in the camera frame")
            result["joints"] = dict(result["joints"], **state["registration"].joints(
                result["camera_from_marker"], seed=result["joints"]))
            result["registered"] = True
        writer.write(index, result)
        if result["status"] != "lost":
            # What the camera saw is written as it is; if it puts the rig inside itself, say so.
            rig_module.set_joints(rig, {j: result["joints"][j] for j in solved}, limit_motion=False)
            for a, b, depth in rig_module.collisions(rig):
                say(f"frame {index} ({name}): flagged: the mapped configuration puts {a} {depth:.3f} mm into {b}")
            moved_mm, moved_deg = kin.displacement("marker", state["reference_joints"], result["joints"])
            if moved_mm > REFERENCE_DRIFT_MM or moved_deg > REFERENCE_DRIFT_DEG:
                here = rig_module.joint_values(rig)
                view, view_mask = camera(here)
                mapper.set_reference(mapper.build_reference(view, view_mask, here, SMALL_MARKER_HESSIAN_THRESHOLD))
                state["reference_joints"] = here
                state["renders"] += 1
            if save_blend:
                for j in solved:
                    rig.keyframe_insert(data_path=f'["{j}"]', frame=index + 1)
        elif result.get("message"):
            say(f"frame {index} ({name}): lost: {result['message']}")
        state["mapped"] = index + 1
        if debug_dir and frame is not None:
            debug_images.write_frame_images(debug_dir, index, frame, result, setup)
        progress.update(index + 1, result["status"])

    def on_result_whole(*args):
        with safe_writes.whole():  # a frame's row and its keyframes, or neither
            on_result(*args)

    try:
        results = frame_mapping.map_frames(mapper, source, on_result_whole, render=camera if max_renders > 0 else None,
                                   max_renders=max_renders, average=average, setup=setup, settled_takes=settled_takes)
    finally:
        try:
            writer.close()
            progress.close()
        finally:
            if save_blend:  # an interrupted run too: the keyframes so far
                save_keyframed_scene(save_blend, state.get("mapped", 0), say)
    say(f"track: {os.path.abspath(out_csv)} ({state['renders']} reference renders)")
    say(frame_mapping.summary_line(results))
    return results
