"""A camera off the set-up's assumptions (issue 17): a Cycles scene of the home configuration
(another renderer than the twin's native references) through camera models whose gamma the
set-up does not know, mapped by the default mapper. Its depth must not follow the gamma, and its
good frames must be reported tracked."""
import os

import cv2
import numpy as np
import pytest

from semtwin import _native, trajectories
from conftest import DATA, ROOT

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
FRAMES = 8


@pytest.fixture(scope="module")
def home_scene():
    setup = _native.load_setup(SETUP)
    kin = _native.KinematicTree(setup)
    home = kin.home()
    scene = cv2.imread(os.path.join(DATA, "cycles_scenes", "home.exr"), cv2.IMREAD_UNCHANGED)
    assert scene is not None and scene.dtype == np.float32
    image, mask, _ = _native.IrRenderer(setup).render(home)
    truth = np.linalg.inv(kin.chamber_from_camera(home)) @ kin.chamber_from_frame("marker", home)
    return setup, home, scene, _native.build_reference_map(setup, image, mask, home), truth[:3, 3]


def depth_errors(home_scene, gamma, fitted):
    """Each frame's camera-frame error along the line of sight (um) and its status."""
    setup, home, scene, reference, truth = home_scene
    camera = dict(trajectories.CAMERA, gamma=gamma)
    errors, statuses = [], []
    for i in range(FRAMES):
        mapper = _native.FrameMapper(setup, reference, home, frame_to_frame=False, response_exponent=fitted)
        r = mapper.process(_native.simulate_ir_capture(scene, seed=i + 1, **camera))
        statuses.append(r["status"])
        if r["status"] != "lost":
            errors.append(1000 * (np.array(r["camera_from_marker"])[2, 3] - truth[2]))
    return np.array(errors), statuses


def test_a_camera_with_another_gamma_maps_home_at_the_same_depth_and_is_tracked(home_scene):
    # The set-up says 0.45; the same frames' noise (seeds) for every gamma, so the means compare.
    at = {g: depth_errors(home_scene, g, fitted=True) for g in (0.45, 0.38, 0.55)}
    for g, (errors, statuses) in at.items():
        assert statuses.count("tracked") == FRAMES, (g, statuses)
        print(f"gamma {g}: depth error {errors.mean():+.1f} um (scatter {errors.std():.1f})")
    shift = max(abs(at[g][0].mean() - at[0.45][0].mean()) for g in (0.38, 0.55))
    # Measured: 14 um (-57, -70, -62 um). Through the set-up's curve: -152 um at 0.38, +184 um at 0.55.
    assert shift < 40, shift
    # The common offset is the native references against Cycles' render (docs/results.md).
    assert abs(at[0.45][0].mean()) < 150


def test_without_the_fitted_response_the_gamma_moves_the_depth(home_scene):
    # What the test above guards against: the set-up's curve read on a camera of another gamma.
    low, _ = depth_errors(home_scene, 0.38, fitted=False)
    high, _ = depth_errors(home_scene, 0.55, fitted=False)
    print(f"set-up's curve: depth error {low.mean():+.1f} um at gamma 0.38, {high.mean():+.1f} um at 0.55")
    assert high.mean() - low.mean() > 100
