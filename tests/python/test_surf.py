"""semtwin.surf / semtwin.match from Python: dtypes, options, ground truth, bad input."""
import os

import cv2
import numpy as np
import pytest

import semtwin
from conftest import DATA, OPENCV_DATA


def oxford(sequence, n):
    image = cv2.imread(os.path.join(DATA, "oxford", sequence, "img%d.png" % n), cv2.IMREAD_GRAYSCALE)
    assert image is not None
    return image


def homography(sequence, n):
    return np.loadtxt(os.path.join(DATA, "oxford", sequence, "H1to%dp" % n))


def opencv_matrix(path, name):
    # cv2.FileStorage trips over this file in Debian's OpenCV 4.6; the XML is simple enough to read.
    import xml.etree.ElementTree as ElementTree

    node = ElementTree.parse(path).getroot().find(name)
    rows, cols = int(node.find("rows").text), int(node.find("cols").text)
    return np.array(node.find("data").text.split(), float).reshape(rows, cols)


def correct(a, b, pairs, h, pixels=3.0):
    p = np.c_[a.xy[pairs[:, 0]], np.ones(len(pairs))] @ h.T
    p = p[:, :2] / p[:, 2:]
    return int(np.sum(np.linalg.norm(p - b.xy[pairs[:, 1]], axis=1) <= pixels))


@pytest.fixture(scope="module")
def graf1():
    return oxford("graf", 1)


def test_result_arrays_have_the_documented_shapes(graf1):
    f = semtwin.surf(graf1)
    n = len(f)
    assert n > 3000
    assert f.xy.shape == (n, 2) and f.xy.dtype == np.float64
    assert f.scale.shape == (n,) and f.scale.min() >= 1.2 * 9 / 9 * 0.5
    assert f.angle.shape == (n,) and 0 <= f.angle.min() and f.angle.max() < 360
    assert f.response.shape == (n,) and np.all(np.diff(f.response) <= 0)  # strongest first
    assert set(np.unique(f.laplacian)) == {-1, 1}
    assert f.descriptors.shape == (n, 64) and f.descriptors.dtype == np.float32
    assert np.allclose(np.linalg.norm(f.descriptors, axis=1), 1.0, atol=1e-5)
    assert np.all((f.xy >= 0) & (f.xy < [graf1.shape[1], graf1.shape[0]]))
    e = semtwin.surf(graf1, extended=True)
    assert e.descriptors.shape == (len(e), 128)


def test_depths_agree(graf1):
    a = semtwin.surf(graf1)
    b = semtwin.surf(graf1.astype(np.uint16) * 257)
    c = semtwin.surf(graf1.astype(np.float32) / 255.0)
    for other in (b, c):
        assert len(other) == len(a)
        assert np.allclose(other.xy, a.xy, atol=1e-3)


def test_deterministic_and_thread_count_free(graf1):
    a = semtwin.surf(graf1)
    b = semtwin.surf(graf1, threads=2)
    assert np.array_equal(a.xy, b.xy) and np.array_equal(a.descriptors, b.descriptors)
    assert np.array_equal(a.descriptors, semtwin.surf(graf1).descriptors)


def test_upright_gives_zero_angles(graf1):
    assert np.all(semtwin.surf(graf1, upright=True).angle == 0)


def test_roi_keeps_exactly_the_features_inside(graf1):
    full = semtwin.surf(graf1, upright=True)
    x, y, w, h = 200, 150, 320, 240
    part = semtwin.surf(graf1, upright=True, roi=(x, y, w, h))
    px = np.floor(full.xy + 0.5)
    inside = (px[:, 0] >= x) & (px[:, 0] < x + w) & (px[:, 1] >= y) & (px[:, 1] < y + h)
    assert len(part) == int(inside.sum()) > 100
    assert np.allclose(part.xy, full.xy[inside])


def test_mask_restricts_features(graf1):
    mask = np.zeros(graf1.shape, bool)
    mask[:, : graf1.shape[1] // 2] = True
    f = semtwin.surf(graf1, mask=mask)
    assert len(f) > 500 and np.all(f.xy[:, 0] < graf1.shape[1] / 2 + 0.5)
    g = semtwin.surf(graf1, mask=mask.astype(np.uint8))
    assert len(g) == len(f)


def test_matches_graf_1_to_3_from_opencv_data():
    a = cv2.imread(os.path.join(OPENCV_DATA, "graf1.png"), cv2.IMREAD_GRAYSCALE)
    b = cv2.imread(os.path.join(OPENCV_DATA, "graf3.png"), cv2.IMREAD_GRAYSCALE)
    h = opencv_matrix(os.path.join(OPENCV_DATA, "H1to3p.xml"), "H13")
    fa, fb = semtwin.surf(a), semtwin.surf(b)
    pairs, distances = semtwin.match(fa, fb, ratio=0.8, mutual=False)
    assert pairs.shape[1] == 2 and len(distances) == len(pairs)
    assert np.all(fa.laplacian[pairs[:, 0]] == fb.laplacian[pairs[:, 1]])
    d = np.sum((fa.descriptors[pairs[:, 0]] - fb.descriptors[pairs[:, 1]]) ** 2, axis=1)
    assert np.allclose(distances, d, atol=1e-5)
    # OpenCV contrib's SURF: 212 correct on this pair; we measure 357 (341 with Bay's 4 layers at 16).
    assert correct(fa, fb, pairs, h) >= 345


@pytest.mark.parametrize("n, floor", [(2, 950), (4, 420), (6, 22)])
def test_boat_correct_matches(n, floor):
    a, b = semtwin.surf(oxford("boat", 1)), semtwin.surf(oxford("boat", n))
    pairs, _ = semtwin.match(a, b, ratio=0.8, mutual=False)
    assert correct(a, b, pairs, homography("boat", n)) >= floor


def test_mutual_is_a_subset_and_plain_arrays_match(graf1):
    a = semtwin.surf(graf1)
    b = semtwin.surf(oxford("graf", 2))
    loose, _ = semtwin.match(a, b, mutual=False)
    strict, _ = semtwin.match(a, b, mutual=True)
    assert 0 < len(strict) < len(loose)
    assert {tuple(p) for p in strict} <= {tuple(p) for p in loose}
    plain, dist = semtwin.match(a.descriptors, b.descriptors)
    assert len(plain) > 0 and dist.dtype == np.float32


@pytest.mark.parametrize(
    "image",
    [
        np.zeros((0, 0), np.uint8),
        np.zeros((0, 50), np.uint8),
        np.zeros((1, 1), np.uint8),
        np.zeros((5, 100), np.float32),
        np.zeros((40, 40, 3), np.uint8),
        np.zeros(100, np.uint8),
        np.zeros((40, 40), np.float64),
        np.zeros((40, 40), np.int32),
        np.zeros((40, 40), bool),
        np.full((40, 40), np.nan, np.float32),
        [[0] * 40] * 40,
        None,
    ],
)
def test_bad_images_raise_value_error(image):
    with pytest.raises(ValueError):
        semtwin.surf(image)


def test_nan_pixel_is_named():
    image = np.zeros((40, 40), np.float32)
    image[3, 7] = np.inf
    with pytest.raises(ValueError, match="x=7, y=3"):
        semtwin.surf(image)


def test_bad_options_raise_value_error(graf1):
    for kwargs in (
        dict(octaves=0),
        dict(layers=2),
        dict(hessian_threshold=-1.0),
        dict(roi=(700, 0, 200, 100)),
        dict(roi=(0, 0, 0, 10)),
        dict(mask=np.ones((10, 10), bool)),
        dict(mask=np.ones(graf1.shape, np.float32)),
        dict(mask=[[1]]),
        dict(roi=(0, 0, 10)),
        dict(roi=(0.5, 0, 10, 10)),
        dict(roi="0 0 10 10"),
        dict(threads=-1),
    ):
        with pytest.raises(ValueError):
            semtwin.surf(graf1, **kwargs)
    f = semtwin.surf(graf1)
    with pytest.raises(ValueError):
        semtwin.match(f, f, ratio=1.5)
    with pytest.raises(ValueError):
        semtwin.match(f.descriptors, semtwin.surf(graf1, extended=True).descriptors)
    with pytest.raises(ValueError):
        semtwin.match(f.descriptors.astype(np.float64), f.descriptors)


def test_small_flat_image_has_no_features():
    assert len(semtwin.surf(np.full((20, 20), 128, np.uint8))) == 0
