"""Rendering only the box around the marker: the twin's references use it to afford many more
Cycles samples. Inside the box the pixels must be the full frame's (same seed, same samples:
Cycles' sampling pattern is per pixel), the rest black, and the box must hold the whole marker."""
import json
import os

import bpy
import cv2
import numpy as np
import pytest

from semtwin import frame_mapping
from semtwin.conventions import grey_from_colour
from semtwin.blender import rig as rig_module
from semtwin.blender import render


def _linear(path):
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    assert image is not None, path
    return grey_from_colour(image, "BGR")


def test_marker_box_render_equals_the_full_frame_inside_and_is_black_outside(rig, tmp_path):
    setup, kin = rig_module.setup_of(rig)
    joints = kin.validate({"stage.x": 12.8, "stage.tilt": 3.0})
    rig_module.set_joints(rig, joints)
    box = frame_mapping.marker_pixel_box(setup, joints)
    assert box is not None
    x0, y0, x1, y1 = box
    # A tenth or so of the frame: that is the saving.
    assert (x1 - x0) * (y1 - y0) < 0.2 * setup.camera.width * setup.camera.height

    full = render.render_ir(str(tmp_path / "full.exr"), passes=("index",), samples=4, seed=3)
    part = render.render_ir(str(tmp_path / "part.exr"), passes=("index",), samples=4, seed=3, region=box)
    a, b = _linear(full["image"]), _linear(part["image"])
    assert a.shape == b.shape == (setup.camera.height, setup.camera.width)
    inside = np.zeros(a.shape, bool)
    inside[y0:y1, x0:x1] = True
    # One pixel in from the box's edge: the pixel filter's reach differs at the border itself.
    core = np.zeros(a.shape, bool)
    core[y0 + 2:y1 - 2, x0 + 2:x1 - 2] = True
    assert np.max(np.abs(a[core] - b[core])) < 1e-4
    assert np.max(np.abs(b[~inside])) == 0.0

    # The whole marker (its index-pass pixels) lies inside the box, with room to spare.
    with open(full["sidecar"], encoding="utf-8") as f:
        mask = frame_mapping.marker_mask_from_index_pass(full["passes"]["index"], json.load(f))
    ys, xs = np.nonzero(mask)
    assert xs.size > 1000
    assert xs.min() >= x0 + 20 and xs.max() < x1 - 20 and ys.min() >= y0 + 20 and ys.max() < y1 - 20


def test_a_region_outside_the_frame_is_refused(rig, tmp_path):
    with pytest.raises(ValueError, match="holds no pixel"):
        render.render_ir(str(tmp_path / "x.png"), samples=1, region=(700, 0, 800, 10))


def test_a_linear_exr_reduced_to_grey_is_the_png_of_the_same_render(rig, tmp_path):
    """The "captured" frames come from linear EXRs, the twin's references from grey PNGs: both
    must hold the same grey. The chamber is not quite grey (its materials and highlights are
    tinted), so one channel of the EXR is a different picture."""
    setup, kin = rig_module.setup_of(rig)
    box = frame_mapping.marker_pixel_box(setup, kin.home())
    png = render.render_ir(str(tmp_path / "a.png"), samples=4, seed=3, region=box, bit_depth=16)
    exr = render.render_ir(str(tmp_path / "a.exr"), samples=4, seed=3, region=box)
    encoded = cv2.imread(png["image"], cv2.IMREAD_UNCHANGED).astype(np.float64) / 65535
    colour = cv2.imread(exr["image"], cv2.IMREAD_UNCHANGED)
    assert colour.ndim == 3 and colour.shape[2] >= 3

    def srgb(linear):
        linear = np.clip(linear, 0, 1)
        return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)

    x0, y0, x1, y1 = box
    inside = (slice(y0, y1), slice(x0, x1))
    grey = srgb(grey_from_colour(colour, "BGR"))
    assert np.max(np.abs(grey[inside] - encoded[inside])) < 2e-3  # 16-bit steps and Blender's dither
    one_channel = srgb(colour[..., 0].astype(np.float64))
    assert np.max(np.abs(one_channel[inside] - encoded[inside])) > 1e-2


def test_adaptive_sampling_is_deterministic_recorded_and_checked(rig, tmp_path):
    setup, kin = rig_module.setup_of(rig)
    box = frame_mapping.marker_pixel_box(setup, kin.home())
    a = render.render_ir(str(tmp_path / "a.exr"), samples=64, seed=5, region=box, noise_threshold=0.05)
    b = render.render_ir(str(tmp_path / "b.exr"), samples=64, seed=5, region=box, noise_threshold=0.05)
    fixed = render.render_ir(str(tmp_path / "c.exr"), samples=64, seed=5, region=box)
    ga, gb, gc = (_linear(r["image"]) for r in (a, b, fixed))
    assert np.array_equal(ga, gb)
    assert not np.array_equal(ga, gc)  # some pixels stopped early
    with open(a["sidecar"], encoding="utf-8") as f:
        assert json.load(f)["noise_threshold"] == 0.05
    with pytest.raises(ValueError, match="noise threshold"):
        render.render_ir(str(tmp_path / "d.exr"), samples=64, noise_threshold=0.0)
    # A fixed-sample render after an adaptive one is fixed again.
    render.render_ir(str(tmp_path / "e.exr"), samples=1, region=box)
    assert not bpy.context.scene.cycles.use_adaptive_sampling


def test_the_twin_camera_renders_a_configuration_once_and_puts_the_rig_back(rig, tmp_path):
    from semtwin.blender.map_run import TwinCamera

    setup, kin = rig_module.setup_of(rig)
    before = rig_module.joint_values(rig)
    camera = TwinCamera(rig, 4, str(tmp_path))
    moved = kin.validate({"stage.x": 12.6})
    image, mask = camera(moved)
    assert camera.count == 1 and image.dtype == np.uint16 and mask.any()
    again, again_mask = camera(dict(moved))
    assert camera.count == 1  # the same configuration: kept, not rendered again
    assert np.array_equal(again, image) and np.array_equal(again_mask, mask)
    other, _ = camera(kin.validate({"stage.x": 12.7}))
    assert camera.count == 2 and not np.array_equal(other, image)
    # Another take of a view: the same configuration with its own Monte Carlo noise, kept apart.
    take, take_mask = camera(moved, take=1)
    assert camera.count == 3 and np.array_equal(take_mask, mask)
    differs = take.astype(float) != image.astype(float)
    assert differs[mask].mean() > 0.05  # 4 samples: most of the marker's pixels are noise
    assert np.array_equal(camera(moved, take=1)[0], take) and camera.count == 3
    for bad in (-1, 0.5):
        with pytest.raises(ValueError, match="take"):
            camera(moved, take=bad)
    assert rig_module.joint_values(rig) == before


def _marker_box_and_cubes(rig, image):
    setup, kin = rig_module.setup_of(rig)
    x0, y0, x1, y1 = frame_mapping.marker_pixel_box(setup, kin.home(), margin_px=0)
    inside = np.zeros(image.shape, bool)
    inside[y0:y1, x0:x1] = True
    return inside, inside & (image > 0.1)  # the white cubes' faces


def test_a_render_per_light_is_the_same_picture_with_less_noise(rig, tmp_path):
    setup, kin = rig_module.setup_of(rig)
    box = frame_mapping.marker_pixel_box(setup, kin.home())

    def picture(name, seed, samples, per_light):
        out = render.render_ir(str(tmp_path / f"{name}.exr"), samples=samples, seed=seed, region=box,
                               per_light=per_light, passes=("index",) if name == "split_a" else ())
        return out, _linear(out["image"])

    split_a, a = picture("split_a", 3, 32, True)
    _, b = picture("split_b", 4, 32, True)
    _, c = picture("joint_c", 3, 64, False)  # the same samples in all as the two lights' renders
    _, d = picture("joint_d", 4, 64, False)
    with open(split_a["sidecar"], encoding="utf-8") as f:
        side = json.load(f)
    assert side["per_light"] == ["light:chamber_fill", "light:ir_illuminator"]
    assert os.path.exists(split_a["passes"]["index"])
    marker, cubes = _marker_box_and_cubes(rig, c)
    assert cubes.sum() > 300
    # The same picture: light adds up (the marker box's mean within 1 %, the cubes' within 2 %).
    assert abs(a[marker].mean() / c[marker].mean() - 1) < 0.01
    assert abs(a[cubes].mean() / c[cubes].mean() - 1) < 0.02
    # Less noise on the cubes (measured: 0.0053 against 0.0076 at 256 / 512 samples); robust
    # spreads, as at these few samples a handful of fireflies would decide a standard deviation.
    def spread(x):
        return 1.4826 * np.median(np.abs(x - np.median(x)))

    split_noise, joint_noise = spread((a - b)[cubes]), spread((c - d)[cubes])
    assert split_noise < 0.85 * joint_noise, (split_noise, joint_noise)
    # Encoded as a single render is: the PNG of a sum is the sum's EXR in sRGB.
    png = render.render_ir(str(tmp_path / "split_a.png"), samples=32, seed=3, region=box, bit_depth=16,
                           per_light=True)
    encoded = cv2.imread(png["image"], cv2.IMREAD_UNCHANGED).astype(np.float64) / 65535
    srgb = np.where(np.clip(a, 0, 1) <= 0.0031308, 12.92 * np.clip(a, 0, 1),
                    1.055 * np.clip(a, 0, 1) ** (1 / 2.4) - 0.055)
    assert np.max(np.abs(srgb[marker] - encoded[marker])) < 2e-3
    assert not any(o.hide_render for o in bpy.data.objects if o.type == "LIGHT")


def test_repeated_renders_are_the_mean_of_renders_with_their_own_seeds(rig, tmp_path):
    setup, kin = rig_module.setup_of(rig)
    box = frame_mapping.marker_pixel_box(setup, kin.home())
    marker, _ = _marker_box_and_cubes(rig, np.ones((setup.camera.height, setup.camera.width)))

    def picture(name, seed, **options):
        out = render.render_ir(str(tmp_path / f"{name}.exr"), samples=8, seed=seed, region=box, **options)
        return out, _linear(out["image"])

    repeated, mean = picture("repeated", 3, repeats=2)
    _, first = picture("first", 3)
    _, second = picture("second", 4)
    assert np.max(np.abs(mean - (first + second) / 2)[marker]) < 1e-5
    assert np.abs(first - second)[marker].mean() > 1e-3  # two seeds, two noises
    with open(repeated["sidecar"], encoding="utf-8") as f:
        written = json.load(f)
        assert written["repeats"] == 2 and written["seed"] == 3
    # With per_light, each repeat renders every light: seeds 3, 4 for the first, 5, 6 for the second.
    _, both = picture("both", 3, repeats=2, per_light=True)
    _, split_first = picture("split_first", 3, per_light=True)
    _, split_second = picture("split_second", 5, per_light=True)
    assert np.max(np.abs(both - (split_first + split_second) / 2)[marker]) < 1e-5
    for bad in (0, 1.5):
        with pytest.raises(ValueError, match="repeats"):
            render.render_ir(str(tmp_path / "bad.exr"), samples=1, region=box, repeats=bad)


def test_the_ir_camera_sees_only_the_chamber(rig, tmp_path):
    setup, kin = rig_module.setup_of(rig)
    box = frame_mapping.marker_pixel_box(setup, kin.home())
    before = _linear(render.render_ir(str(tmp_path / "before.exr"), samples=4, region=box)["image"])
    # A stray lamp and a world, as a new file or the user's scene brings them.
    data = bpy.data.lights.new("stray", "POINT")
    data.energy = 1e6
    lamp = bpy.data.objects.new("stray", data)
    bpy.context.scene.collection.objects.link(lamp)
    camera = bpy.context.scene.objects["camera:" + setup.camera.name]
    lamp.location = camera.matrix_world.translation
    world = bpy.data.worlds.new("stray_world")
    bpy.context.scene.world = world
    after = _linear(render.render_ir(str(tmp_path / "after.exr"), samples=4, region=box)["image"])
    assert np.array_equal(before, after)
    assert not lamp.hide_render and bpy.context.scene.world == world
    # What hangs from the rig is part of the chamber: the lamp on the camera's body lights it.
    lamp.parent = camera
    lamp.matrix_parent_inverse = camera.matrix_world.inverted()
    lit = _linear(render.render_ir(str(tmp_path / "lit.exr"), samples=4, region=box)["image"])
    assert lit.mean() > 2 * before.mean()
