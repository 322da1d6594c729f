"""The temporal noise filter (semtwin.StaticFrameAverage) on a real photograph with simulated camera
noise: a still scene is averaged (noise down by sqrt(N)), a moved one restarts the average."""
import os

import cv2
import numpy as np
import pytest

import semtwin
from conftest import DATA


@pytest.fixture(scope="module")
def boat():
    path = os.path.join(DATA, "oxford", "boat", "img1.png")
    image = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    assert image is not None, "test data missing: " + path
    return image.astype(np.float32)


def noisy(image, sigma, seed):
    rng = np.random.default_rng(seed)
    return np.clip(image + rng.normal(0, sigma, image.shape), 0, 255).astype(np.uint8)


def test_a_still_scene_is_averaged_and_its_noise_falls_by_sqrt_n(boat):
    average = semtwin.StaticFrameAverage(max_frames=16)
    for k in range(16):
        mean = average.push(noisy(boat, 6.0, k))
    assert average.count == 16 and not average.restarted
    assert average.noise == pytest.approx(6.0, rel=0.25)
    inside = (boat > 20) & (boat < 235)  # away from clipping
    rms = np.sqrt(np.mean((mean * 255.0 - boat)[inside] ** 2))
    assert rms < 6.0 / np.sqrt(16) * 1.4  # quantisation adds a little


def test_a_moved_scene_restarts_the_average(boat):
    average = semtwin.StaticFrameAverage(max_frames=16)
    for k in range(6):
        average.push(noisy(boat, 6.0, k))
    moved = np.roll(boat, 2, axis=1)  # the whole view shifted by 2 px
    mean = average.push(noisy(moved, 6.0, 99))
    assert average.restarted and average.count == 1
    assert np.abs(mean * 255.0 - moved)[:, 4:-4].mean() < 6.0  # the new frame, not a smear of both


def test_bad_frames_are_refused():
    average = semtwin.StaticFrameAverage()
    with pytest.raises(ValueError):
        average.push(np.zeros((0, 0), np.uint8))
    with pytest.raises(ValueError):
        average.push(np.zeros((4, 4, 2), np.float64))
    with pytest.raises(ValueError):
        semtwin.StaticFrameAverage(max_frames=0)


def test_with_the_setup_the_average_is_taken_in_linear_radiance(boat):
    """The IR camera model (noise on radiance, then a gamma of 0.45, the reference set-up's
    response) on the boat photograph taken as radiance: the mean of the encoded frames is darker
    than the noise-free frame, most in the dark; the linear mean is not."""
    setup = semtwin.load_setup(os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "hitachi_s4500.json"))
    radiance = np.ascontiguousarray((boat / 255.0) ** (1 / 0.45) * 0.6, np.float32)
    camera = dict(gamma=0.45, line_jitter_px=0.0)
    truth = semtwin.simulate_ir_capture(radiance, shot_noise=0.0, read_noise=0.0, bit_depth=16, **camera) / 65535.0
    encoded, linear = semtwin.StaticFrameAverage(max_frames=128), semtwin.StaticFrameAverage(max_frames=128, setup=setup)
    for k in range(128):
        frame = semtwin.simulate_ir_capture(radiance, seed=k, **camera)
        mean_encoded, mean_linear = encoded.push(frame), linear.push(frame)
    assert encoded.count == 128 and linear.count == 128
    dark = truth < 0.25
    bias_encoded = 255 * np.mean((mean_encoded - truth)[dark])
    bias_linear = 255 * np.mean((mean_linear - truth)[dark])
    assert bias_encoded < -0.5  # grey levels
    assert abs(bias_linear) < 0.1 * abs(bias_encoded)
