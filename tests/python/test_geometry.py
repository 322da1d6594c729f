"""semtwin's plane geometry from Python: homographies, POSIT, refinement, estimate_pose.

References are independent of the code under test: OpenCV's projectPoints (with its distortion
model), solvePnP, SIFT matches against the Oxford ground-truth homographies, and the Franka
robot's own kinematics for ViSP's real eye-in-hand chessboard images.
"""
import os

import cv2
import numpy as np
import pytest

import semtwin
from conftest import DATA

K_PAPER = np.array([[1024.0, 0, 301.5], [0, 1024.0, 287.5], [0, 0, 1]])


def marker(side=6, size=10.0):
    g = np.linspace(-size / 2, size / 2, side)
    xx, yy = np.meshgrid(g, g)
    return np.column_stack([xx.ravel(), yy.ravel(), np.zeros(side * side)])


def rotation(rvec_deg):
    return cv2.Rodrigues(np.radians(np.asarray(rvec_deg, float)))[0]


def project(X, R, t, K=K_PAPER, dist=None):
    rvec = cv2.Rodrigues(R)[0]
    x, _ = cv2.projectPoints(X, rvec, np.asarray(t, float), K, dist if dist is not None else np.zeros(5))
    return x.reshape(-1, 2)


def angle_deg(Ra, Rb):
    # atan2 of the sine (from the skew part) and the cosine (from the trace): arccos of the cosine
    # alone cannot resolve angles below ~1e-6 deg (its argument is 1 - theta^2 / 2 in doubles), so
    # the last bits of R decided whether a pose exact to 1e-12 deg passed a 1e-6 deg bound.
    M = Ra.T @ Rb
    s = 0.5 * np.linalg.norm([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    c = 0.5 * (np.trace(M) - 1)
    return np.degrees(np.arctan2(s, c))


# --- homography -----------------------------------------------------------------------------

H_TRUE = np.array([[1.05, 0.1, 20], [-0.07, 0.95, 15], [1.2e-4, -2e-4, 1]])


def apply_h(H, p):
    q = np.column_stack([p, np.ones(len(p))]) @ H.T
    return q[:, :2] / q[:, 2:]


def test_homography_dlt_is_exact_on_exact_points():
    rng = np.random.default_rng(1)
    src = rng.uniform(0, 600, (20, 2))
    H = semtwin.homography_dlt(src, apply_h(H_TRUE, src))
    assert H.shape == (3, 3)
    np.testing.assert_allclose(H, H_TRUE, rtol=1e-9, atol=1e-12)
    # and it agrees with OpenCV's plain least-squares fit
    Hcv, _ = cv2.findHomography(src, apply_h(H_TRUE, src), 0)
    np.testing.assert_allclose(H, Hcv, rtol=1e-6, atol=1e-9)


def test_find_homography_separates_inliers_from_half_outliers():
    rng = np.random.default_rng(2)
    n = 500
    src = rng.uniform(0, 600, (n, 2))
    truth = rng.uniform(size=n) >= 0.5
    dst = apply_h(H_TRUE, src) + rng.normal(0, 1.0, (n, 2))
    dst[~truth] = rng.uniform(0, 600, ((~truth).sum(), 2))
    H, mask = semtwin.find_homography(src, dst, threshold_px=3.0, confidence=0.999, max_iters=2000)
    assert mask.dtype == bool and mask.shape == (n,)
    assert (mask & truth).sum() > 0.97 * truth.sum()
    assert (mask & ~truth).sum() < 10
    err = np.linalg.norm(apply_h(H, src[truth]) - apply_h(H_TRUE, src[truth]), axis=1).mean()
    assert err < 0.3
    # the same correspondences through OpenCV's USAC: we are no worse than 10 % above it
    Hcv, _ = cv2.findHomography(src, dst, cv2.USAC_DEFAULT, 3.0)
    err_cv = np.linalg.norm(apply_h(Hcv, src[truth]) - apply_h(H_TRUE, src[truth]), axis=1).mean()
    assert err < 1.1 * err_cv


def test_find_homography_without_a_model_returns_none():
    t = np.arange(30.0)
    src = np.column_stack([10 * t, 5 * t + 3])  # all on one line
    dst = np.column_stack([7 * t + 1, 2 * t])
    H, mask = semtwin.find_homography(src, dst)
    assert H is None and not mask.any()


@pytest.mark.parametrize(
    "src,dst,kwargs",
    [
        (np.zeros((3, 2)), np.zeros((3, 2)), {}),  # fewer than 4
        (np.zeros((5, 3)), np.zeros((5, 2)), {}),  # wrong shape
        (np.zeros((5, 2)), np.zeros((6, 2)), {}),  # counts differ
        (np.full((5, 2), np.nan), np.zeros((5, 2)), {}),
        (np.random.default_rng(0).uniform(size=(8, 2)), np.random.default_rng(1).uniform(size=(8, 2)), {"threshold_px": -1}),
        (np.random.default_rng(0).uniform(size=(8, 2)), np.random.default_rng(1).uniform(size=(8, 2)), {"confidence": 1.0}),
    ],
)
def test_find_homography_rejects_bad_input(src, dst, kwargs):
    with pytest.raises(ValueError):
        semtwin.find_homography(src, dst, **kwargs)


def test_homography_dlt_rejects_degenerate_points():
    line = np.column_stack([np.arange(6.0), 2 * np.arange(6.0)])
    with pytest.raises(ValueError):
        semtwin.homography_dlt(line, line)
    four = np.array([[0, 0], [10, 10], [20, 20], [5, 30.0]])  # three of four collinear
    with pytest.raises(ValueError):
        semtwin.homography_dlt(four, apply_h(H_TRUE, four))


def _sift_pair(seq, j):
    d = os.path.join(DATA, "oxford", seq)
    im1 = cv2.imread(os.path.join(d, "img1.png"), cv2.IMREAD_GRAYSCALE)
    imj = cv2.imread(os.path.join(d, f"img{j}.png"), cv2.IMREAD_GRAYSCALE)
    Ht = np.loadtxt(os.path.join(d, f"H1to{j}p"))
    sift = cv2.SIFT_create(4000)
    k1, d1 = sift.detectAndCompute(im1, None)
    kj, dj = sift.detectAndCompute(imj, None)
    pairs = [m for m in cv2.BFMatcher(cv2.NORM_L2).knnMatch(d1, dj, k=2) if len(m) == 2]
    good = [m[0] for m in pairs if m[0].distance < 0.8 * m[1].distance]
    src = np.array([k1[m.queryIdx].pt for m in good], float)
    dst = np.array([kj[m.trainIdx].pt for m in good], float)
    ys, xs = np.mgrid[0 : im1.shape[0] : 20, 0 : im1.shape[1] : 20]
    grid = np.column_stack([xs.ravel(), ys.ravel()]).astype(float)
    inside = apply_h(Ht, grid)
    keep = (inside[:, 0] >= 0) & (inside[:, 1] >= 0) & (inside[:, 0] < imj.shape[1]) & (inside[:, 1] < imj.shape[0])
    return src, dst, Ht, grid[keep]


# SIFT matches stand in for our SURF, which is written in parallel. Bounds: about twice what the
# benchmark measured (docs/geometry.md), and at most OpenCV USAC's error plus a margin.
@pytest.mark.parametrize("seq,j,bound", [("boat", 2, 0.4), ("bikes", 3, 0.8), ("leuven", 4, 0.5), ("ubc", 3, 0.1), ("graf", 2, 1.2)])
def test_oxford_pairs_against_the_true_homography(seq, j, bound):
    src, dst, Ht, grid = _sift_pair(seq, j)
    H, mask = semtwin.find_homography(src, dst, threshold_px=3.0)
    err = np.linalg.norm(apply_h(H, grid) - apply_h(Ht, grid), axis=1).mean()
    Hcv, _ = cv2.findHomography(src, dst, cv2.USAC_DEFAULT, 3.0)
    err_cv = np.linalg.norm(apply_h(Hcv, grid) - apply_h(Ht, grid), axis=1).mean()
    assert err < bound
    assert err < 1.2 * err_cv + 0.05
    assert mask.sum() > 0.5 * len(src)


# --- POSIT and refinement --------------------------------------------------------------------


def test_posit_coplanar_returns_both_branches_best_first():
    X = marker()
    R, t = rotation([25, -15, 40]), np.array([3.0, -2.0, 100.0])
    x = project(X, R, t)
    branches = semtwin.posit_coplanar(X, x, K_PAPER)
    assert len(branches) == 2
    best, other = branches
    assert angle_deg(best.R, R) < 1e-6 and np.linalg.norm(best.t - t) < 1e-6
    assert best.converged and best.error_px < 1e-5
    assert other.error_px > best.error_px and angle_deg(other.R, R) > 5
    # the paper's branch rule reaches the same pose on exact data
    paper = semtwin.posit_coplanar(X, x, K_PAPER, branch_rule="error")[0]
    assert angle_deg(paper.R, R) < 1e-6


def test_posit_classic_for_a_volume_and_scaled_orthographic():
    X = np.array([[sx * 5, sy * 5, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-4.0, 6.0)])
    R, t = rotation([10, 30, -5]), np.array([-4.0, 6.0, 120.0])
    b = semtwin.posit(X, project(X, R, t), K_PAPER)
    assert angle_deg(b.R, R) < 1e-6 and np.linalg.norm(b.t - t) < 1e-6
    with pytest.raises(ValueError):
        semtwin.posit(marker(), project(marker(), R, t), K_PAPER)  # coplanar: use posit_coplanar
    small = marker(6, 1.0)
    far_t = np.array([0.0, 0.0, 1000.0])
    sop = semtwin.pose_scaled_orthographic(small, project(small, R, far_t), K_PAPER)
    assert 1 <= len(sop) <= 2 and sop[0].iterations == 1
    assert angle_deg(sop[0].R, R) < 0.5


def test_refine_pose_matches_opencv_lm_and_gives_a_covariance():
    X = marker()
    R, t = rotation([30, 10, 80]), np.array([1.0, -1.0, 100.0])
    rng = np.random.default_rng(3)
    x = project(X, R, t) + rng.normal(0, 0.5, (36, 2))
    r = semtwin.refine_pose(X, x, K_PAPER, R, t)
    ok, rvec, tvec = cv2.solvePnP(X, x, K_PAPER, None, cv2.Rodrigues(R)[0], t.copy(), True, cv2.SOLVEPNP_ITERATIVE)
    assert angle_deg(r.R, cv2.Rodrigues(rvec)[0]) < 1e-4
    np.testing.assert_allclose(r.t, tvec.ravel(), atol=1e-4)
    assert r.converged and r.errors_px.shape == (36,)
    assert abs(r.rms_px - np.sqrt(np.mean(r.errors_px**2))) < 1e-12
    C = r.covariance
    assert C.shape == (6, 6) and np.allclose(C, C.T) and np.all(np.linalg.eigvalsh(C) > 0)
    with pytest.raises(ValueError):
        semtwin.refine_pose(X, x, K_PAPER, R, np.array([0, 0, -100.0]))  # behind the camera
    with pytest.raises(ValueError):
        semtwin.refine_pose(X, x, K_PAPER, R, t, loss="tukey")


def test_refine_pose_robust_loss():
    X = marker()
    R, t = rotation([20, 0, 0]), np.array([0.0, 0.0, 100.0])
    x = project(X, R, t)
    x[[3, 10, 17, 22, 30]] += [25, -30]
    plain = semtwin.refine_pose(X, x, K_PAPER, R, t)
    cauchy = semtwin.refine_pose(X, x, K_PAPER, R, t, loss="cauchy", loss_scale_px=1.0)
    assert angle_deg(cauchy.R, R) < 0.2 * angle_deg(plain.R, R)


# --- estimate_pose ---------------------------------------------------------------------------


def test_estimate_pose_exact_and_with_opencv_distortion():
    X = marker()
    R, t = rotation([-30, 20, 150]), np.array([4.0, -3.0, 98.0])
    e = semtwin.estimate_pose(X, project(X, R, t), K_PAPER)
    assert e.ok and e.status == "ok" and e.coplanar
    assert angle_deg(e.R, R) < 1e-7 and np.linalg.norm(e.t - t) < 1e-7
    assert e.errors_px.max() < 1e-6 and e.has_alternative and e.alternative_R.shape == (3, 3)
    M = e.camera_from_marker
    np.testing.assert_allclose(M[:3, :3], e.R)
    np.testing.assert_allclose(M[:3, 3], e.t)
    # distortion in OpenCV's own model and ordering (k1 k2 p1 p2 k3)
    dist = np.array([-0.25, 0.08, 5e-4, -1e-3, 0.01])
    ed = semtwin.estimate_pose(X, project(X, R, t, dist=dist), K_PAPER, dist_coeffs=dist)
    assert ed.ok and angle_deg(ed.R, R) < 1e-6 and np.linalg.norm(ed.t - t) < 1e-6


def test_estimate_pose_matches_opencv_iterative_on_noisy_views():
    X = marker()
    rng = np.random.default_rng(4)
    worse = 0
    for _ in range(40):
        R = rotation(np.concatenate([rng.uniform(-30, 30, 2), [rng.uniform(0, 360)]]))
        t = np.array([rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(90, 110)])
        x = project(X, R, t) + rng.normal(0, 1.0, (36, 2))
        e = semtwin.estimate_pose(X, x, K_PAPER)
        assert e.ok, e.message
        ok, rvec, tvec = cv2.solvePnP(X, x, K_PAPER, None, flags=cv2.SOLVEPNP_ITERATIVE)
        rms_cv = np.sqrt(np.mean(np.sum((project(X, cv2.Rodrigues(rvec)[0], tvec.ravel()) - x) ** 2, axis=1)))
        worse += e.rms_px > rms_cv * (1 + 1e-6)
    assert worse == 0


def test_estimate_pose_previous_pose_resolves_ambiguity():
    X = marker(4, 2.0)
    R, t = rotation([12, 0, 0]), np.array([0.0, 0.0, 300.0])
    x = project(X, R, t) + np.random.default_rng(23).normal(0, 0.3, (16, 2))
    free = semtwin.estimate_pose(X, x, K_PAPER)
    assert free.has_alternative
    if not free.ambiguous:
        pytest.fail("scene meant to be ambiguous is not")
    assert angle_deg(free.R, free.alternative_R) > 1.0  # two genuinely different poses
    towards = semtwin.estimate_pose(X, x, K_PAPER, previous_R=free.alternative_R, previous_t=free.alternative_t)
    assert angle_deg(towards.R, free.alternative_R) < 1e-4  # a flat valley; the branches are degrees apart
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X, x, K_PAPER, previous_R=free.R)  # t missing


def test_estimate_pose_reports_degenerate_data_as_status():
    X = marker()
    x = project(X, rotation([20, 0, 0]), [0, 0, 100.0])
    assert semtwin.estimate_pose(X[:3], x[:3], K_PAPER).status == "too_few_points"
    bad = x.copy()
    bad[4, 1] = np.nan
    assert semtwin.estimate_pose(X, bad, K_PAPER).status == "not_finite"
    rep = x.copy()
    rep[5] = rep[6]
    assert semtwin.estimate_pose(X, rep, K_PAPER).status == "repeated_points"
    line = np.column_stack([np.arange(6.0), np.zeros(6), np.zeros(6)])
    assert semtwin.estimate_pose(line, x[:6], K_PAPER).status == "collinear_points"
    shuffled = x[np.random.default_rng(5).permutation(36)]
    assert not semtwin.estimate_pose(X, shuffled, K_PAPER).ok
    # half of a box behind the camera
    box = np.array([[sx * 5, sy * 5, sz * 50] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    p = box + [0.5, 0.3, 0]
    img = p[:, :2] / p[:, 2:] * 1024 + [301.5, 287.5]
    assert not semtwin.estimate_pose(box, img, K_PAPER).ok


def test_estimate_pose_rejects_malformed_arguments():
    X = marker()
    x = project(X, rotation([20, 0, 0]), [0, 0, 100.0])
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X, x[:20], K_PAPER)
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X[:, :2], x, K_PAPER)
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X, x, np.eye(2))
    K = K_PAPER.copy()
    K[0, 0] = -1
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X, x, K)
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X, x, K_PAPER, dist_coeffs=np.zeros(3))
    with pytest.raises(ValueError):
        semtwin.estimate_pose(X, x, K_PAPER, loss="l1")


# --- a real-image check nobody here wrote ----------------------------------------------------

HANDEYE = os.path.join(DATA, "visp-handeye", "eye-in-hand")


def _franka_pose(path):
    v = [float(line.split("[")[1].split("]")[0]) for line in open(path) if "[" in line]
    R = cv2.Rodrigues(np.array(v[3:6]))[0]
    return R, np.array(v[:3]) * 1000.0  # m -> mm


def test_hand_eye_consistency_on_real_images():
    K = np.array([[607.5931, 0, 323.4628], [0, 607.5750, 243.2553], [0, 0, 1]])
    X = np.array([[c * 23.6, r * 23.6, 0.0] for r in range(6) for c in range(9)])
    Rg, tg, Rc, tc = [], [], [], []
    for i in range(1, 9):
        im = cv2.imread(os.path.join(HANDEYE, f"franka_image-{i}.png"), cv2.IMREAD_GRAYSCALE)
        found, corners = cv2.findChessboardCorners(im, (9, 6))
        assert found
        corners = cv2.cornerSubPix(im, corners, (11, 11), (-1, -1), (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-4))
        e = semtwin.estimate_pose(X, corners.reshape(-1, 2).astype(float), K)
        assert e.ok and e.rms_px < 1.0, e.message
        assert e.alternative_rms_px > 5 * e.rms_px  # the board is large in view: no ambiguity
        R, t = _franka_pose(os.path.join(HANDEYE, f"franka_pose_rPe_{i}.yaml"))
        Rg.append(R), tg.append(t), Rc.append(e.R), tc.append(e.t)
    R_ec, t_ec = cv2.calibrateHandEye(Rg, tg, Rc, tc, method=cv2.CALIB_HAND_EYE_PARK)
    # base_from_board must be the same for every image
    Rb = [Rg[i] @ R_ec @ Rc[i] for i in range(8)]
    tb = [Rg[i] @ (R_ec @ tc[i] + t_ec.ravel()) + tg[i] for i in range(8)]
    U, _, Vt = np.linalg.svd(sum(Rb))
    Rm = U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt
    tm = np.mean(tb, axis=0)
    rot = np.mean([angle_deg(R, Rm) for R in Rb])
    trans = np.mean([np.linalg.norm(t - tm) for t in tb])
    # ViSP's tutorial reports 0.46 deg / 5.4 mm on these images; the benchmark measures 0.44 / 5.3.
    assert rot < 0.5 and trans < 6.0, (rot, trans)
