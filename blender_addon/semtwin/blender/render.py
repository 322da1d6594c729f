"""Virtual photographs from the rig's IR camera: Cycles on the CPU, deterministic, grey PNG or EXR,
with optional per-pixel passes (object index, chamber position, depth) and a JSON sidecar that
records the camera model and joint values the picture was taken with."""

import json
import os
import time
from contextlib import contextmanager

import bpy
import numpy as np
from mathutils import Vector

from . import rig as rig_module
from .. import safe_writes

PASSES = ("index", "position", "depth")
_PASS_SOCKETS = {"index": "IndexOB", "position": "Position", "depth": "Depth"}
DEFAULT_SAMPLES = 16


def configure_cycles(scene, samples=DEFAULT_SAMPLES, seed=0, noise_threshold=None):
    """Cycles on the CPU, deterministic: the same configuration and seed render the same pixels.

    With noise_threshold, sampling is adaptive: `samples` is each pixel's maximum, and a pixel
    stops once Cycles' estimate of its relative noise is below the threshold (after at least
    1/32 of the maximum). The marker's edges and penumbrae, where the Monte Carlo noise sits and
    where the pose is measured, then get the samples the flat faces do not need."""
    if noise_threshold is not None and not noise_threshold > 0:
        raise ValueError(f"the noise threshold must be positive, got {noise_threshold}")
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = int(samples)
    cycles.use_adaptive_sampling = noise_threshold is not None
    if noise_threshold is not None:
        cycles.adaptive_threshold = float(noise_threshold)
        cycles.adaptive_min_samples = max(16, int(samples) // 32)
    cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
    cycles.seed = int(seed)
    cycles.use_animated_seed = False
    cycles.max_bounces = 4
    cycles.diffuse_bounces = 2
    cycles.glossy_bounces = 2
    cycles.transmission_bounces = 0
    cycles.transparent_max_bounces = 2
    cycles.caustics_reflective = False
    cycles.caustics_refractive = False
    cycles.pixel_filter_type = "BLACKMAN_HARRIS"
    cycles.filter_width = 1.5
    scene.render.use_persistent_data = True  # later renders of the same scene skip the scene export
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"  # linear radiance to sRGB, no filmic curve
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = "sRGB"


def _output_format(path, bit_depth):
    ext = os.path.splitext(path)[1].lower()
    if ext == ".png":
        if bit_depth not in (8, 16):
            raise ValueError(f"--bit-depth must be 8 or 16 for PNG, got {bit_depth}")
        return "PNG", str(bit_depth)
    if ext == ".exr":
        return "OPEN_EXR", "32"
    raise ValueError(f"{path}: the output must be a .png or .exr file")


def _compositor_for_passes(scene, directory, stem, passes):
    """Render layers into the composite output, and each pass into its own EXR file."""
    scene.use_nodes = True
    tree = scene.node_tree
    tree.nodes.clear()
    layers = tree.nodes.new("CompositorNodeRLayers")
    composite = tree.nodes.new("CompositorNodeComposite")
    tree.links.new(layers.outputs["Image"], composite.inputs["Image"])
    if not passes:
        return None
    out = tree.nodes.new("CompositorNodeOutputFile")
    out.base_path = directory
    out.format.file_format = "OPEN_EXR"
    out.format.color_depth = "32"
    out.format.exr_codec = "ZIP"
    out.file_slots.clear()
    for name in passes:
        out.file_slots.new(f"{stem}_{name}_")
        slot_input = out.inputs[-1]
        tree.links.new(layers.outputs[_PASS_SOCKETS[name]], slot_input)
    return out


def render_ir(out_path, scene=None, bit_depth=8, passes=(), samples=DEFAULT_SAMPLES, sensor=None, sensor_seed=1,
              seed=None, region=None, noise_threshold=None, per_light=False, repeats=1):
    """Renders the rig's IR camera to out_path (.png grey 8/16-bit or .exr float) and
    the chosen passes beside it. Returns a dict: image, passes {name: path}, sidecar, seconds, K.

    sensor="ir" passes the linear render through the analogue IR camera model
    (semtwin.simulate_ir_capture, seeded by sensor_seed) before writing a PNG: a "captured" frame,
    for tests and demos, never for the twin's own reference. `seed` is Cycles' Monte Carlo seed
    (default: sensor_seed for a captured frame, 0 for the twin's own renders).

    region=(x0, y0, x1, y1), in pixels (x1, y1 exclusive), renders only that box at full size,
    the rest black: the twin's reference needs only the marker, and a box a few percent of the
    frame buys many more samples (less Monte Carlo noise on the marker's edges) for the same time.
    noise_threshold makes the sampling adaptive (see configure_cycles), `samples` its maximum.

    per_light renders each of the chamber's lights alone and adds the linear pictures (light is
    additive, so the sum is the same picture). Cycles picks one light per sample; in one render
    the marker, lit almost only by the IR illuminator, loses the samples spent on the others and
    gains their selection noise. Best with noise_threshold: a dim light's render stops early,
    while with fixed samples each light costs a whole render.

    repeats > 1 renders that many times with independent seeds and averages the linear pictures:
    the Monte Carlo noise left after adaptive sampling falls by sqrt(repeats), which a lower
    noise_threshold buys less surely (the sampler stops on its own noise estimate)."""
    scene = scene or bpy.context.scene
    rig = rig_module.find_rig(scene)
    file_format, depth = _checked_render_request(rig, out_path, bit_depth, passes, sensor, repeats)
    setup, kin = rig_module.setup_of(rig)
    scene.camera = scene.objects["camera:" + setup.camera.name]

    out_path = os.path.abspath(out_path)
    directory, filename = os.path.split(out_path)
    stem = os.path.splitext(filename)[0]
    os.makedirs(directory, exist_ok=True)

    # A captured frame gets its own Monte Carlo noise, as a real camera's noise is its own.
    if seed is None:
        seed = sensor_seed if sensor else 0
    configure_cycles(scene, samples=samples, seed=seed, noise_threshold=noise_threshold)
    view_layer = scene.view_layers[0]
    view_layer.use_pass_object_index = "index" in passes
    view_layer.use_pass_position = "position" in passes
    view_layer.use_pass_z = "depth" in passes
    _compositor_for_passes(scene, directory, stem, passes)
    render_path = out_path
    if sensor:  # the sensor model wants linear radiance
        render_path = os.path.join(directory, f".{stem}_linear.exr")
        file_format, depth = "OPEN_EXR", "32"
    _set_output(scene, render_path, file_format, depth)
    region = _border(scene, region, setup.camera.width, setup.camera.height)
    lights = _chamber_lights(scene) if per_light else []
    # Each render shows one group of lights: one light each (per_light), or all as they are.
    groups = [[light] for light in lights] if len(lights) > 1 else [None]

    started = time.perf_counter()
    try:
        with _only_the_chamber(scene):
            if len(groups) > 1 or repeats > 1:
                _render_summed(scene, lights, groups, int(repeats), render_path, directory, stem, passes, seed)
            else:
                bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        scene.render.use_border = False
    seconds = time.perf_counter() - started
    # Cycles draws an ideal pinhole: the calibrated lens's distortion is put on by a per-pixel
    # remap (semtwin.distort_image), before the sensor, as light meets the lens first.
    lens_distorted = _lens_distorts(setup)
    if lens_distorted:
        _distort_file(render_path, setup, "linear")
    if sensor:
        _capture_through_sensor(render_path, out_path, bit_depth, sensor_seed)

    pass_paths = _collect_passes(scene, directory, stem, passes, setup if lens_distorted else None)
    joints = rig_module.joint_values(rig)
    K = setup.camera.K
    sidecar = {
        "image": out_path,
        "passes": pass_paths,
        "setup": rig.get(rig_module.SETUP_PATH, ""),
        "joints": joints,
        "K": np.asarray(K).tolist(),
        "chamber_from_camera": np.asarray(kin.chamber_from_camera(joints)).tolist(),
        "resolution": [setup.camera.width, setup.camera.height],
        "body_of_index": {str(i + 1): b.name for i, b in enumerate(setup.bodies)},
        "samples": int(samples),
        "noise_threshold": noise_threshold,
        "region": list(region) if region else None,
        "per_light": [o.name for o in lights] if len(lights) > 1 else None,
        "repeats": int(repeats),
        "seed": int(seed),  # Cycles' seed of the first render; the others' follow (_render_summed)
        "render_seconds": seconds,
        "camera": scene.camera.name,
        "sensor": {"model": sensor, "seed": int(sensor_seed)} if sensor else None,
        "lens_distortion": list(setup.camera.distortion) if lens_distorted else None,
    }
    sidecar_path = os.path.join(directory, stem + ".json")
    safe_writes.replace_atomically(sidecar_path, json.dumps(sidecar, indent=1))
    return {"image": out_path, "passes": pass_paths, "sidecar": sidecar_path, "seconds": seconds, "K": K}


def _checked_render_request(rig, out_path, bit_depth, passes, sensor, repeats):
    """The output's (file format, colour depth) for render_ir's arguments; ValueError for a
    scene without a rig, unknown passes or sensor, or a bad repeat count."""
    if rig is None:
        raise ValueError("the scene holds no semtwin rig: build one first")
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats must be a whole number of at least 1, got {repeats!r}")
    unknown = [p for p in passes if p not in PASSES]
    if unknown:
        raise ValueError(f"unknown pass {unknown[0]!r} (passes: {', '.join(PASSES)})")
    file_format, depth = _output_format(out_path, bit_depth)
    if sensor not in (None, "ir"):
        raise ValueError(f"unknown sensor model {sensor!r} (known: ir)")
    if sensor and file_format != "PNG":
        raise ValueError("a captured frame (--sensor ir) is written as PNG")
    return file_format, depth


def _set_output(scene, render_path, file_format, depth):
    """The still's file: grey, at render_path exactly (no frame number or extension added)."""
    settings = scene.render.image_settings
    settings.file_format = file_format
    settings.color_mode = "BW"
    settings.color_depth = depth
    if file_format == "PNG":
        settings.compression = 15
    scene.render.filepath = render_path
    scene.render.use_file_extension = False


def _collect_passes(scene, directory, stem, passes, distorting_setup):
    """The compositor's pass files renamed to <stem>_<pass>.exr ({name: path}); with a set-up
    whose lens distorts, each is distorted too (nearest: labels and positions are not blended
    across an edge)."""
    pass_paths = {}
    for name in passes:
        written = os.path.join(directory, f"{stem}_{name}_{scene.frame_current:04d}")
        if not os.path.exists(written):
            written += ".exr"
        final = os.path.join(directory, f"{stem}_{name}.exr")
        os.replace(written, final)
        if distorting_setup is not None:
            _distort_file(final, distorting_setup, "nearest")
        pass_paths[name] = final
    return pass_paths


def _chamber_objects(scene):
    """The rig's objects and whatever hangs from them (a sample parented to the stage, say)."""
    collection = bpy.data.collections.get(rig_module.COLLECTION)
    rig = set(collection.all_objects) if collection else set()
    chamber = set(rig)
    for obj in scene.objects:
        parent = obj.parent
        while parent is not None and parent not in rig:
            parent = parent.parent
        if parent is not None:
            chamber.add(obj)
    return chamber


def _chamber_lights(scene):
    """The rig's lights that render, in a fixed order."""
    return sorted((o for o in _chamber_objects(scene) if o.type == "LIGHT" and not o.hide_render),
                  key=lambda o: o.name)


@contextmanager
def _only_the_chamber(scene):
    """The IR camera sees the chamber alone: objects neither in the rig nor hanging from it (a new
    file's cube, light and camera, the user's own) are hidden from the render and the world is
    dark, as the closed chamber is; all is put back afterwards."""
    chamber = _chamber_objects(scene)
    others = [o for o in scene.objects if o not in chamber and not o.hide_render]
    world = scene.world
    try:
        for o in others:
            o.hide_render = True
        scene.world = None
        yield
    finally:
        for o in others:
            o.hide_render = False
        scene.world = world


def _render_summed(scene, lights, groups, repeats, out_path, directory, stem, passes, seed):
    """One render per group of lights (None: all of them) and repeat, each written as linear EXR
    with its own seed; the groups summed and the repeats averaged, and the result written to
    out_path through the scene's own output settings (the same encoding as a single render's).
    The passes come with the first render."""
    settings = scene.render.image_settings
    final = (settings.file_format, settings.color_mode, settings.color_depth)
    parts, total, width, height = [], None, 0, 0
    try:
        for r in range(repeats):
            for k, group in enumerate(groups):
                for light in lights:
                    light.hide_render = group is not None and light not in group
                index = r * len(groups) + k
                scene.cycles.seed = int(seed) + index  # each render its own noise
                _compositor_for_passes(scene, directory, stem, passes if index == 0 else ())
                parts.append(os.path.join(directory, f".{stem}_part{index}.exr"))
                settings.file_format, settings.color_mode, settings.color_depth = "OPEN_EXR", "RGBA", "32"
                scene.render.filepath = parts[-1]
                bpy.ops.render.render(write_still=True, scene=scene.name)
                image = bpy.data.images.load(parts[-1])
                try:
                    width, height = image.size
                    pixels = np.empty(width * height * 4, np.float32)
                    image.pixels.foreach_get(pixels)
                finally:
                    bpy.data.images.remove(image)
                if total is None:
                    total = pixels
                else:
                    total[0::4] += pixels[0::4]
                    total[1::4] += pixels[1::4]
                    total[2::4] += pixels[2::4]  # alpha: the first render's
        if repeats > 1:
            total[0::4] /= repeats
            total[1::4] /= repeats
            total[2::4] /= repeats
        summed = bpy.data.images.new(f".{stem}_sum", width, height, alpha=True, float_buffer=True)
        try:
            summed.colorspace_settings.name = "Linear"
            summed.pixels.foreach_set(total)
            settings.file_format, settings.color_mode, settings.color_depth = final
            summed.save_render(out_path, scene=scene)
        finally:
            bpy.data.images.remove(summed)
    finally:
        for light in lights:
            light.hide_render = False
        settings.file_format, settings.color_mode, settings.color_depth = final
        scene.render.filepath = out_path
        for part in parts:
            if os.path.exists(part):
                os.remove(part)


def _border(scene, region, width, height):
    """Sets Cycles' render border to the pixel box `region` (or clears it); returns the box used."""
    scene.render.use_border = False
    if region is None:
        return None
    x0, y0, x1, y1 = (int(v) for v in region)
    x0, x1 = max(0, min(x0, width)), max(0, min(x1, width))
    y0, y1 = max(0, min(y0, height)), max(0, min(y1, height))
    if x1 - x0 < 1 or y1 - y0 < 1:
        raise ValueError(f"render region {tuple(region)} holds no pixel of the {width}x{height} frame")
    r = scene.render
    r.use_border, r.use_crop_to_border = True, False
    # Blender's border is a fraction of the frame with y up; OpenCV's rows go down.
    r.border_min_x, r.border_max_x = x0 / width, x1 / width
    r.border_min_y, r.border_max_y = 1 - y1 / height, 1 - y0 / height
    return (x0, y0, x1, y1)


def _lens_distorts(setup):
    return any(v != 0 for v in setup.camera.distortion)


def _distort_file(path, setup, resampling):
    """Rewrites a pinhole render (PNG or EXR, any channels) as the set-up's distorting lens shows it."""
    import cv2

    from .. import _native

    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise OSError(f"could not read {path} to put the lens's distortion on it")
    K, distortion = np.asarray(setup.camera.K), list(setup.camera.distortion)
    if image.ndim == 2:
        out = _native.distort_image(np.ascontiguousarray(image), K, distortion, resampling)
    else:
        out = np.dstack([_native.distort_image(np.ascontiguousarray(image[..., c]), K, distortion, resampling)
                         for c in range(image.shape[2])])
    if not cv2.imwrite(path, out):
        raise OSError(f"could not write {path}")


def _capture_through_sensor(linear_path, out_path, bit_depth, seed):
    import cv2

    from .. import _native
    from ..conventions import grey_from_colour, opencv_image_from_blender_pixels

    image = bpy.data.images.load(linear_path)
    try:
        w, h = image.size
        linear = grey_from_colour(opencv_image_from_blender_pixels(image.pixels[:], w, h, image.channels), "RGB")
    finally:
        bpy.data.images.remove(image)
        os.remove(linear_path)
    captured = _native.simulate_ir_capture(np.ascontiguousarray(linear), seed=int(seed), bit_depth=int(bit_depth))
    if not cv2.imwrite(out_path, captured):
        raise OSError(f"could not write {out_path}")


def render_overview(out_path, scene=None, samples=32, resolution=(800, 600)):
    """A picture of the chamber for people, from the free overview camera, lit by a temporary key
    light beside it and a soft grey surrounding (the closed chamber itself is dark). The IR camera's
    settings are restored afterwards. The chamber's walls are left out so that the surrounding
    light reaches in."""
    scene = scene or bpy.context.scene
    camera = scene.objects.get("camera:overview")
    if camera is None:
        raise ValueError("the scene holds no semtwin rig: build one first")
    saved_world = scene.world
    world = bpy.data.worlds.new("semtwin_overview_surrounding")
    world.use_nodes = True
    background = world.node_tree.nodes["Background"].inputs
    background["Color"].default_value = (0.6, 0.62, 0.65, 1.0)
    background["Strength"].default_value = 0.6
    scene.world = world
    walls = [o for o in scene.objects if o.get("semtwin_role") == "chamber" and not o.hide_render]
    for wall in walls:
        wall.hide_render = True
    saved = (scene.camera, scene.render.resolution_x, scene.render.resolution_y,
             scene.render.pixel_aspect_x, scene.render.pixel_aspect_y)
    light_data = bpy.data.lights.new("semtwin_overview_key", "AREA")
    light_data.energy = 0.4 * rig_module.LIGHT_POWER_SCALE
    light_data.size = 120.0
    key = bpy.data.objects.new("semtwin_overview_key", light_data)
    scene.collection.objects.link(key)
    key.matrix_world = camera.matrix_world
    key.location = camera.matrix_world @ Vector((-60.0, 60.0, 0.0))
    key.visible_camera = False
    try:
        scene.render.resolution_x, scene.render.resolution_y = resolution
        scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
        configure_cycles(scene, samples=samples)
        _compositor_for_passes(scene, os.path.dirname(os.path.abspath(out_path)), "overview", ())
        settings = scene.render.image_settings
        settings.file_format, settings.color_mode, settings.color_depth = "PNG", "RGB", "8"
        scene.camera = camera
        scene.render.filepath = os.path.abspath(out_path)
        started = time.perf_counter()
        bpy.ops.render.render(write_still=True, scene=scene.name)
        seconds = time.perf_counter() - started
    finally:
        bpy.data.objects.remove(key)
        bpy.data.lights.remove(light_data)
        scene.world = saved_world
        bpy.data.worlds.remove(world)
        for wall in walls:
            wall.hide_render = False
        (scene.camera, scene.render.resolution_x, scene.render.resolution_y,
         scene.render.pixel_aspect_x, scene.render.pixel_aspect_y) = saved
    return {"image": os.path.abspath(out_path), "seconds": seconds}
