"""The named conversions between OpenCV's and Blender's camera and pixel conventions."""
import numpy as np
import pytest

from semtwin import conventions as cv


def test_pixel_conversions_are_inverse_and_half_a_pixel_apart():
    h = 576
    # The bottom-left pixel's centre is (0.5, 0.5) in Blender and (0, 575) in OpenCV.
    np.testing.assert_allclose(cv.opencv_from_blender_pixels([0.5, 0.5], h), [0.0, 575.0])
    pts = np.random.default_rng(0).uniform(0, 600, (50, 2))
    np.testing.assert_allclose(cv.blender_from_opencv_pixels(cv.opencv_from_blender_pixels(pts, h), h), pts)


def test_camera_frame_flip():
    # A Blender camera looks along -Z with +Y up; OpenCV along +z with y down.
    m = cv.blender_local_from_opencv(np.eye(4))
    np.testing.assert_allclose(m[:3, 2], [0, 0, -1])
    np.testing.assert_allclose(cv.opencv_from_blender_local(m), np.eye(4))


@pytest.mark.parametrize("pitch,pp", [((0.0083, 0.0083), (301.5, 287.5)), ((0.0083, 0.009), (280.25, 301.75))])
def test_blender_camera_settings_round_trip(pitch, pp):
    s = cv.blender_camera_settings(604, 576, 8.5, pitch, pp)
    K = cv.intrinsics_from_blender_camera(604, 576, s["lens"], s["sensor_width"], s["shift_x"], s["shift_y"],
                                          s["pixel_aspect_x"], s["pixel_aspect_y"])
    np.testing.assert_allclose(K, [[8.5 / pitch[0], 0, pp[0]], [0, 8.5 / pitch[1], pp[1]], [0, 0, 1]], atol=1e-9)


def test_project_refuses_points_behind_the_camera():
    with pytest.raises(ValueError, match="behind"):
        cv.project(np.eye(3), np.eye(4), [[0, 0, -1.0]])


def test_blender_image_rows_are_flipped_to_opencv_order():
    flat = np.arange(2 * 3 * 4, dtype=np.float32)  # rows from the bottom
    img = cv.opencv_image_from_blender_pixels(flat, 3, 2)
    assert img[0, 0, 0] == 12.0  # the top row is Blender's last


def test_grey_from_colour_uses_rec709_weights_in_either_channel_order():
    rgb = np.random.default_rng(1).uniform(0, 2, (5, 7, 3)).astype(np.float32)
    expected = 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]
    np.testing.assert_allclose(cv.grey_from_colour(rgb, "RGB"), expected, rtol=1e-6)
    bgra = np.concatenate([rgb[..., ::-1], np.ones((5, 7, 1), np.float32)], axis=-1)
    np.testing.assert_allclose(cv.grey_from_colour(bgra, "BGR"), expected, rtol=1e-6)
    grey = np.ones((5, 7), np.uint16)
    assert cv.grey_from_colour(grey).dtype == np.float32
    with pytest.raises(ValueError, match="order"):
        cv.grey_from_colour(rgb, "GBR")
    with pytest.raises(ValueError, match="channels"):
        cv.grey_from_colour(rgb[..., :2])
