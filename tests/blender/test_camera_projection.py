"""The virtual IR camera photographs the chamber where the C++ camera model says it should.

Small emissive spheres are placed on the marker (plate corners and cube tops) in the rig; their
centres projected with the set-up's K and the C++ kinematics must coincide with the intensity
centroids of the spheres in the Cycles render. Half a pixel is the size of the convention errors
this is here to catch, so the tolerance is well below it."""
import json
import os

import cv2
import numpy as np
import pytest

from semtwin import _native
from semtwin.blender import rig as rig_module
from semtwin.blender import render
from semtwin.conventions import opencv_image_from_blender_pixels, project

from conftest import REFERENCE

TOLERANCE_PX = 0.1
DOT_RADIUS_MM = 0.15


def marker_points(setup):
    marker = setup.marker
    return np.vstack([marker.plate_corners, marker.cube_top_centres])


def add_dots(points_marker):
    import bpy

    emit = bpy.data.materials.new("dot")
    emit.use_nodes = True
    nodes = emit.node_tree.nodes
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    em = nodes.new("ShaderNodeEmission")
    em.inputs["Strength"].default_value = 5.0
    emit.node_tree.links.new(em.outputs["Emission"], out.inputs["Surface"])
    for obj in bpy.context.scene.objects:
        obj.hide_render = True
    marker_frame = bpy.data.objects["frame:marker"]
    for i, p in enumerate(points_marker):
        bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, radius=DOT_RADIUS_MM)
        dot = bpy.context.active_object
        dot.name = f"dot{i}"
        dot.data.materials.append(emit)
        dot.parent = marker_frame
        dot.matrix_parent_inverse.identity()
        dot.location = tuple(p)
        dot.hide_render = False


def dot_centroids(path):
    import bpy

    img = bpy.data.images.load(path)
    w, h = img.size
    grey = opencv_image_from_blender_pixels(img.pixels[:], w, h)[..., 0]
    bpy.data.images.remove(img)
    mask = (grey > 0.05 * grey.max()).astype(np.uint8)
    count, labels = cv2.connectedComponents(mask)
    ys, xs = np.mgrid[0:h, 0:w]
    centroids = []
    for label in range(1, count):
        weight = grey * (labels == label)
        centroids.append([(weight * xs).sum() / weight.sum(), (weight * ys).sum() / weight.sum()])
    return np.array(centroids)


def render_and_compare(tmp_path, setup_path, joints):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = rig_module.build_rig(setup_path)
    accepted = rig_module.set_joints(rig, joints)
    setup, kin = rig_module.setup_of(rig)
    points = marker_points(setup)
    add_dots(points)
    out = str(tmp_path / "dots.exr")
    render.render_ir(out, samples=32)

    camera_from_chamber = np.linalg.inv(kin.chamber_from_camera(accepted))
    chamber_from_marker = kin.chamber_from_frame("marker", accepted)
    world = points @ chamber_from_marker[:3, :3].T + chamber_from_marker[:3, 3]
    expected = project(setup.camera.K, camera_from_chamber, world)
    pinhole = expected
    if any(setup.camera.distortion):  # through the lens by OpenCV's own model, independent of ours
        camera_points = world @ camera_from_chamber[:3, :3].T + camera_from_chamber[:3, 3]
        expected = cv2.projectPoints(camera_points, np.zeros(3), np.zeros(3), np.asarray(setup.camera.K),
                                     np.asarray(setup.camera.distortion, float))[0].reshape(-1, 2)
    found = dot_centroids(out)
    assert len(found) == len(expected), "every dot is seen once"
    errors = [np.min(np.linalg.norm(found - e, axis=1)) for e in expected]
    print(f"projection error over {len(errors)} dots: max {max(errors):.3f} px, mean {np.mean(errors):.3f} px")
    assert max(errors) < TOLERANCE_PX
    return errors, np.linalg.norm(pinhole - expected, axis=1)


def test_render_matches_projection_at_home(tmp_path):
    render_and_compare(tmp_path, REFERENCE, {})


def test_render_matches_projection_after_a_stage_move(tmp_path):
    render_and_compare(tmp_path, REFERENCE, {"stage.x": 16.0, "stage.y": 9.0, "stage.z": 12.0,
                                             "stage.tilt": 25.0, "stage.rz": 63.0})


@pytest.mark.parametrize("camera_change", [
    {"principal_point_px": [280.25, 301.75]},
    {"pixel_pitch_mm": [0.0083, 0.0090]},
], ids=["offset_principal_point", "non_square_pixels"])
def test_render_matches_projection_for_other_camera_models(tmp_path, camera_change):
    with open(REFERENCE, encoding="utf-8") as f:
        doc = json.load(f)
    doc["camera"].update(camera_change)
    variant = tmp_path / "variant.json"
    variant.write_text(json.dumps(doc))
    render_and_compare(tmp_path, str(variant), {"stage.tilt": 10.0})


def test_render_honours_the_lens_distortion(tmp_path):
    """A distorted camera (a strong barrel, tangential terms) aimed beside the marker, so that the
    lens moves the dots by pixels: the render (Cycles, then the lens remap) still puts every dot
    where OpenCV's projectPoints does, within the same 0.1 px."""
    with open(REFERENCE, encoding="utf-8") as f:
        doc = json.load(f)
    doc["camera"]["distortion"] = [-0.35, 0.15, 1.5e-3, -1e-3, 0.0]
    mount = next(j for j in doc["joints"] if j["name"] == "chamber.camera_mount")
    mount["origin"]["target"] = [14.0, -12.0, -15.0]  # the marker some 170 px off the axis
    variant = tmp_path / "distorted.json"
    variant.write_text(json.dumps(doc))
    _, moved_by_lens = render_and_compare(tmp_path, str(variant), {})
    print(f"the lens moves the dots by {moved_by_lens.min():.2f}-{moved_by_lens.max():.2f} px")
    assert moved_by_lens.max() > 1.0  # a pinhole render would have failed by this much
