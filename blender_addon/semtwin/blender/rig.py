"""The rigged chamber: a Blender scene built from a set-up description.

Structure (every transform is an object's local matrix, parents with identity parent-inverse):
    rig root "semtwin_rig" (holds one custom property per movable joint, mm or degrees)
      body:chamber
        joint:<name>    fixed local matrix parent_from_joint
          body:<child>  local matrix = the joint's motion, driven by the root's property
            frame:<name>, camera:<name>, light:<name>
Moving one joint's property moves everything its child carries. The set-up's JSON text is stored
on the root, so a saved .blend holds its own source of truth and needs no file beside it.
"""

import math
import os

import bpy
import numpy as np
from mathutils import Matrix

from .. import _native
from ..conventions import blender_camera_settings, blender_local_from_opencv
from . import materials, meshes

RIG_NAME = "semtwin_rig"
SETUP_TEXT = "semtwin_setup_text"
SETUP_PATH = "semtwin_setup_path"
LAST_GOOD = "semtwin_last_good"
COLLECTION = "semtwin"
# Blender lights fall off with distance in scene units taken as metres; the rig's unit is the mm.
LIGHT_POWER_SCALE = 1.0e6

_kinematics_cache = {}
_collision_cache = {}
# What the last move did: {"reached": bool, "stopped_by": (a, b) or None, "distance_mm": float}.
last_motion = {"reached": True, "stopped_by": None, "distance_mm": float("inf")}


def _matrix(m):
    return Matrix([list(map(float, row)) for row in np.asarray(m)])


def _place(obj, parent, local):
    obj.parent = parent
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = _matrix(local)


def _precision(step):
    return max(0, min(6, math.ceil(-math.log10(step) - 1e-9)))


def setup_of(rig):
    """(Setup, KinematicTree) of a rig, parsed once from the JSON text it carries."""
    text = rig[SETUP_TEXT]
    path = rig.get(SETUP_PATH, "")
    key = hash((text, path))
    if key not in _kinematics_cache:
        setup = _native.parse_setup(text, os.path.dirname(path) or ".", path or "<rig>")
        _kinematics_cache[key] = (setup, _native.KinematicTree(setup))
    return _kinematics_cache[key]


def collision_world_of(rig):
    """The rig's collision world (semtwin.CollisionWorld), built once per set-up."""
    setup, _ = setup_of(rig)
    key = hash((rig[SETUP_TEXT], rig.get(SETUP_PATH, "")))
    if key not in _collision_cache:
        _collision_cache[key] = _native.CollisionWorld(setup)
    return _collision_cache[key]


def find_rig(scene=None):
    scene = scene or bpy.context.scene
    obj = scene.objects.get(RIG_NAME)
    if obj is None or SETUP_TEXT not in obj:
        return None
    return obj


def joint_values(rig):
    """The rig's joint values, {name: mm or degrees}."""
    _, kin = setup_of(rig)
    return {name: float(rig[name]) for name in kin.joint_names}


def set_joints(rig, values, limit_motion=True):
    """Moves the rig to `values` ({name: mm or degrees}; joints not named keep their values).

    The values are checked against the limits and snapped to each joint's step by the C++ core;
    on a bad value ValueError says which joint and why, and nothing moves. With limit_motion the
    move goes through the collision world: it stops at the furthest collision-free configuration
    along the way (last_motion says which pair stopped it). Mapping writes what the camera saw
    (limit_motion=False) and has collisions flagged instead. Returns the configuration now in the
    rig."""
    _, kin = setup_of(rig)
    current = joint_values(rig)
    accepted = kin.validate(dict(values), base=current)
    last_motion.update(reached=True, stopped_by=None, distance_mm=float("inf"))
    if limit_motion:
        limit = collision_world_of(rig).limit_motion(accepted, start=current)
        accepted = kin.validate(limit.configuration)
        last_motion.update(reached=limit.reached, stopped_by=limit.stopped_by, distance_mm=limit.distance_mm)
    for name, value in accepted.items():
        rig[name] = value
    rig[LAST_GOOD] = accepted
    rig.update_tag()
    return accepted


def collisions(rig):
    """Pairs of bodies that interpenetrate at the rig's configuration: [(a, b, depth_mm)]."""
    world = collision_world_of(rig)
    return [(p.body_a, p.body_b, p.depth_mm) for p in world.colliding_pairs(joint_values(rig))]


def update_proximity(rig, scene=None):
    """Colours the bodies that are closer than their warning distance (red when colliding, orange
    when near; viewport colour mode 'Object') and returns the warnings, nearest first."""
    scene = scene or bpy.context.scene
    warnings = collision_world_of(rig).warnings(joint_values(rig))
    flagged = {}
    for w in warnings:
        colour = (1.0, 0.1, 0.1, 1.0) if w.distance_mm <= 0 else (1.0, 0.55, 0.0, 1.0)
        for body in (w.body_a, w.body_b):
            if body not in flagged or w.distance_mm <= 0:
                flagged[body] = colour
    for obj in scene.objects:
        body = obj.get("semtwin_body")
        if body is not None:
            colour = flagged.get(body, (1.0, 1.0, 1.0, 1.0))
            if tuple(obj.color) != colour:  # unchanged values must not trigger another update
                obj.color = colour
    return warnings


def enforce_limits(rig):
    """For edits that bypass set_joints (UI sliders, Python assignments): snap to the steps, stop
    the move where it would collide, and put back the last good configuration if a value is out of
    range. Returns the error (or collision) message, or None."""
    _, kin = setup_of(rig)
    current = joint_values(rig)
    last_good = {k: float(v) for k, v in rig[LAST_GOOD].items()}
    try:
        accepted = kin.validate(current)
        error = None
        if any(abs(accepted[k] - last_good[k]) > 1e-12 for k in accepted):
            limit = collision_world_of(rig).limit_motion(accepted, start=last_good)
            if not limit.reached:
                accepted = kin.validate(limit.configuration)
                error = "stopped: {} would touch {}".format(*limit.stopped_by) if limit.stopped_by else \
                    "stopped: the move would collide"
    except ValueError as e:
        accepted = last_good
        error = str(e)
    changed = any(abs(accepted[k] - current[k]) > 1e-12 for k in accepted)
    if changed:
        for name, value in accepted.items():
            rig[name] = value
        rig.update_tag()
    if changed or error:
        rig[LAST_GOOD] = accepted
    return error


def _drive(obj, path, index, rig, prop, expression):
    curve = obj.driver_add(path, index)
    driver = curve.driver
    driver.type = "SCRIPTED"
    var = driver.variables.new()
    var.name = "v"
    var.type = "SINGLE_PROP"
    var.targets[0].id = rig
    var.targets[0].data_path = f'["{prop}"]'
    driver.expression = expression  # a simple expression: Blender evaluates it without Python


def _add_joint_property(rig, joint):
    rig[joint.name] = joint.home
    ui = rig.id_properties_ui(joint.name)
    ui.update(min=joint.lower, max=joint.upper, soft_min=joint.lower, soft_max=joint.upper,
              default=joint.home, precision=_precision(joint.step),
              step=max(1.0, min(100.0, joint.step * 100.0)),
              subtype="DISTANCE" if joint.type == "prismatic" else "NONE",
              description=f"{joint.name}: {joint.type} joint, {joint.lower:g} to {joint.upper:g} {joint.unit}, "
                          f"step {joint.step:g} {joint.unit}")


def _drive_joint_motion(body_obj, rig, joint):
    axis = [float(a) for a in joint.axis]
    if joint.type == "prismatic":
        for i, a in enumerate(axis):
            if a != 0.0:
                _drive(body_obj, "location", i, rig, joint.name, f"v*{a!r}")
    else:
        body_obj.rotation_mode = "AXIS_ANGLE"
        body_obj.rotation_axis_angle = (0.0, *axis)
        _drive(body_obj, "rotation_axis_angle", 0, rig, joint.name, f"v*{math.pi / 180.0!r}")


def _configure_units(scene):
    units = scene.unit_settings
    units.system = "METRIC"
    units.scale_length = 0.001  # one Blender unit is one millimetre
    units.length_unit = "MILLIMETERS"
    units.system_rotation = "DEGREES"


def _make_camera(setup, parent, collection, scene):
    cam = setup.camera
    data = bpy.data.cameras.new(cam.name)
    settings = blender_camera_settings(cam.width, cam.height, cam.focal_length_mm, cam.pixel_pitch_mm,
                                       cam.principal_point_px)
    data.lens = settings["lens"]
    data.sensor_fit = settings["sensor_fit"]
    data.sensor_width = settings["sensor_width"]
    data.shift_x = settings["shift_x"]
    data.shift_y = settings["shift_y"]
    data.clip_start = cam.clip_start_mm
    data.clip_end = cam.clip_end_mm
    obj = bpy.data.objects.new("camera:" + cam.name, data)
    collection.objects.link(obj)
    _place(obj, parent, blender_local_from_opencv(cam.body_from_camera))
    render = scene.render
    render.resolution_x, render.resolution_y = cam.width, cam.height
    render.resolution_percentage = 100
    render.pixel_aspect_x = settings["pixel_aspect_x"]
    render.pixel_aspect_y = settings["pixel_aspect_y"]
    render.fps = max(1, round(cam.frame_rate_hz))
    scene.camera = obj
    return obj


def _make_light(light, parent, collection):
    kind = {"point": "POINT", "area": "AREA", "spot": "SPOT"}[light.type]
    data = bpy.data.lights.new(light.name, kind)
    data.energy = light.power_w * LIGHT_POWER_SCALE
    data.color = tuple(light.color)
    if kind == "AREA":
        data.size = light.size_mm
    else:
        data.shadow_soft_size = light.size_mm / 2.0
    obj = bpy.data.objects.new("light:" + light.name, data)
    collection.objects.link(obj)
    obj.visible_camera = False
    _place(obj, parent, blender_local_from_opencv(light.body_from_light))
    return obj


def _make_overview_camera(collection, parent):
    """A free viewpoint showing stage, manipulators and marker, for people (not for mapping)."""
    data = bpy.data.cameras.new("overview")
    data.lens = 35.0
    data.clip_start = 1.0
    data.clip_end = 2000.0
    obj = bpy.data.objects.new("camera:overview", data)
    collection.objects.link(obj)
    eye = np.array([110.0, -140.0, 70.0])
    target = np.array([0.0, 0.0, -18.0])
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = eye
    _place(obj, parent, blender_local_from_opencv(pose))
    return obj


def clear(scene=None):
    """Removes a previously built rig (objects, and data no longer used)."""
    collection = bpy.data.collections.get(COLLECTION)
    if collection is None:
        return
    owned = [(type(o.data).__name__, o.data.name) for o in collection.objects if o.data is not None]
    for obj in list(collection.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    stores = {"Mesh": bpy.data.meshes, "Camera": bpy.data.cameras}
    for kind, name in owned:
        store = stores.get(kind, bpy.data.lights)
        data = store.get(name)
        if data is not None and data.users == 0:
            store.remove(data)
    bpy.data.collections.remove(collection)


def build_rig(setup_path, scene=None):
    """Builds the rigged chamber of a set-up file into `scene` (replacing an earlier rig) and
    returns the rig root. The joints start at home."""
    scene = scene or bpy.context.scene
    # Validated first: a missing or non-UTF-8 file is then a ValueError naming it, not a traceback.
    setup = _native.load_setup(setup_path)  # validates; ValueError names the bad field
    with open(setup_path, encoding="utf-8") as f:
        text = f.read()
    clear(scene)
    _configure_units(scene)
    collection = bpy.data.collections.new(COLLECTION)
    scene.collection.children.link(collection)

    rig = bpy.data.objects.new(RIG_NAME, None)
    collection.objects.link(rig)
    rig.empty_display_size = 5.0
    rig[SETUP_TEXT] = text
    rig[SETUP_PATH] = bpy.path.abspath(setup_path)
    for joint in setup.joints:
        if joint.movable:
            _add_joint_property(rig, joint)

    body_objects = {}
    for index, body in enumerate(setup.bodies):
        slots = []

        def slot_of(material_name, slots=slots):
            if material_name not in slots:
                slots.append(material_name)
            return slots.index(material_name)

        mesh = meshes.body_mesh("body:" + body.name, body.shapes, slot_of)
        for name in slots:
            mesh.materials.append(materials.material(setup.material(name) if name else None))
        obj = bpy.data.objects.new("body:" + body.name, mesh)
        obj.pass_index = index + 1  # the object-index pass tells bodies apart
        obj["semtwin_body"] = body.name
        obj["semtwin_role"] = body.role
        if body.role == "chamber":
            # The walls enclose everything: drawn as edges in the viewport so that the stage and
            # the manipulators show, rendered solid (the IR camera sees them).
            obj.display_type = "WIRE"
        collection.objects.link(obj)
        body_objects[body.name] = obj
    _place(body_objects["chamber"], rig, np.eye(4))

    for joint in setup.joints:  # parents first
        holder = bpy.data.objects.new("joint:" + joint.name, None)
        holder.empty_display_size = 2.0
        holder.hide_render = True
        collection.objects.link(holder)
        _place(holder, body_objects[joint.parent], joint.parent_from_joint)
        child = body_objects[joint.child]
        _place(child, holder, np.eye(4))
        if joint.movable:
            _drive_joint_motion(child, rig, joint)

    for frame in setup.frames:
        obj = bpy.data.objects.new("frame:" + frame.name, None)
        obj.empty_display_type = "ARROWS"
        obj.empty_display_size = 1.0
        collection.objects.link(obj)
        _place(obj, body_objects[frame.body], frame.body_from_frame)

    _make_camera(setup, body_objects[setup.camera.body], collection, scene)
    for light in setup.lights:
        _make_light(light, body_objects[light.body], collection)
    _make_overview_camera(collection, body_objects["chamber"])

    world = scene.world or bpy.data.worlds.new("semtwin_world")
    scene.world = world
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0

    rig[LAST_GOOD] = {name: float(rig[name]) for name in _native.KinematicTree(setup).joint_names}
    bpy.context.view_layer.update()
    return rig


def world_matrix(obj):
    """An object's evaluated world matrix as a float64 numpy array."""
    return np.array(obj.matrix_world, dtype=float)
