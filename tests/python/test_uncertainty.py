import math

import numpy as np
import pytest

import sensorplan as sp

K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
MAX_INCIDENCE = 80.0


def eq2(x, alpha=79.74, beta=1.31e-3, gamma=8e-3):
    """Eq. 2, written out independently of the library."""
    return beta * (math.exp(alpha / (90 - x)) + math.exp(alpha / (90 + x))) + gamma


def random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def random_network(rng, n, point, normal):
    """n cameras looking at `point` from directions within MAX_INCIDENCE of `normal`."""
    cameras = []
    while len(cameras) < n:
        d = random_unit(rng)
        if np.degrees(np.arccos(np.clip(d @ normal, -1, 1))) >= MAX_INCIDENCE:
            continue
        alpha, beta = np.degrees(np.arctan2(d[1], d[0])), np.degrees(np.arcsin(d[2]))
        cameras.append(sp.Camera(K, sp.look_at_pose(alpha, beta, point, rng.uniform(0.4, 1.5)), 640, 480))
    return cameras


def relative_frobenius(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# --- Eq. 2 ---


@pytest.mark.parametrize(("x", "published"), [(0, 0.014355), (30, 0.015494), (60, 0.028920), (80, 3.8149)])
def test_image_noise_golden_values(x, published):
    # The published values are rounded to 5 significant digits: check them to that precision, and
    # Eq. 2 itself to relative 1e-5.
    y = sp.image_noise(x)
    assert isinstance(y, float)
    assert y == pytest.approx(published, abs=0.5 * 10 ** (math.floor(math.log10(published)) - 4))
    assert y == pytest.approx(eq2(x), rel=1e-5)


def test_image_noise_arrays_keep_their_shape():
    x = np.array([[0.0, 30.0], [60.0, 80.0]])
    y = sp.image_noise(x)
    assert y.shape == (2, 2)
    np.testing.assert_allclose(y, [[eq2(0), eq2(30)], [eq2(60), eq2(80)]], rtol=1e-12)
    np.testing.assert_allclose(sp.image_noise([10.0, 20.0]), [eq2(10), eq2(20)], rtol=1e-12)
    assert isinstance(sp.image_noise(np.float64(45.0)), float)


def test_image_noise_parameters():
    assert sp.image_noise(40.0, alpha=50.0, beta=2e-3, gamma=0.1) == pytest.approx(eq2(40, 50.0, 2e-3, 0.1), rel=1e-12)
    assert sp.NoiseModel(alpha=50.0)(40.0) == pytest.approx(eq2(40, 50.0), rel=1e-12)
    with pytest.raises(ValueError, match="alpha"):
        sp.image_noise(10.0, alpha=-1.0)
    with pytest.raises(TypeError):
        sp.image_noise(10.0, 79.74)  # the parameters are keyword-only


@pytest.mark.parametrize("x", [90.0, 90.01, 120.0, -0.5, -1e-12, float("nan"), float("inf"), 89.95])
def test_image_noise_out_of_range_is_value_error(x):
    with pytest.raises(ValueError, match="incidence"):
        sp.image_noise(x)
    with pytest.raises(ValueError, match="incidence"):
        sp.image_noise(np.array([10.0, x]))


def test_max_finite_incidence():
    limit = sp.NoiseModel().max_finite_incidence
    assert 89.8 < limit < 89.9
    assert math.isfinite(sp.image_noise(limit))


def test_incidence_angle():
    p, n = np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, 3.0])
    assert sp.incidence_angle(p + [0, 0, 2], p, n) == pytest.approx(0.0, abs=1e-12)
    assert sp.incidence_angle(p + [1, 0, 1], p, n) == pytest.approx(45.0)
    assert sp.incidence_angle(p + [0, 0, -2], p, n) == pytest.approx(180.0)
    c = np.array([-0.3, 0.7, 4.0])
    expected = np.degrees(np.arccos((c - p) @ n / np.linalg.norm(c - p) / np.linalg.norm(n)))
    assert sp.incidence_angle(c, p, n) == pytest.approx(expected, rel=1e-12)
    with pytest.raises(ValueError, match="normal"):
        sp.incidence_angle(c, p, [0, 0, 0])


# --- Monte Carlo: the key validation of Eq. 1 ---


@pytest.mark.parametrize(("seed", "n"), [(1, 2), (2, 3), (3, 4), (4, 6), (5, 8)])
def test_covariance_matches_monte_carlo(seed, n):
    rng = np.random.default_rng(seed)
    point, normal = rng.uniform(-0.2, 0.2, 3), random_unit(rng)
    cameras = random_network(rng, n, point, normal)
    variances = np.array([sp.image_noise(sp.incidence_angle(c.position, point, normal)) for c in cameras])
    true_pixels = np.array([c.project(point) for c in cameras])
    draws = 20_000
    # Lambda_p = diag(y, y): independent normal noise of variance y on each image axis.
    noise = rng.normal(size=(draws, n, 2)) * np.sqrt(variances)[None, :, None]
    points = sp.triangulate(cameras, true_pixels + noise, variances)
    assert points.shape == (draws, 3)
    empirical = np.cov(points, rowvar=False)
    predicted = sp.point_covariance(cameras, point, normal)
    assert relative_frobenius(empirical, predicted) <= 0.05
    np.testing.assert_allclose(points.mean(axis=0), point, atol=5 * np.sqrt(np.diag(predicted).max() / draws))


# --- laws of the covariance ---


def network(seed=11, n=4):
    rng = np.random.default_rng(seed)
    point, normal = np.array([0.1, -0.1, 0.2]), random_unit(rng)
    return random_network(rng, n, point, normal), point, normal


def test_k_copies_divide_the_covariance_by_k():
    cameras, point, normal = network()
    once = sp.point_covariance(cameras, point, normal)
    for k in (2, 3, 7):
        np.testing.assert_allclose(sp.point_covariance(cameras * k, point, normal), once / k, rtol=1e-9, atol=0)


def test_twice_as_far_is_four_times_the_covariance():
    cameras, point, normal = network()
    far = []
    for c in cameras:
        pose = c.pose.copy()
        pose[:3, 3] = point + 2.0 * (pose[:3, 3] - point)  # same direction, so the same incidence
        far.append(sp.Camera(c.K, pose, c.width, c.height))
    ratio = sp.point_covariance(far, point, normal) / sp.point_covariance(cameras, point, normal)
    np.testing.assert_allclose(ratio, 4.0, rtol=1e-6)


def test_rotating_the_scene_rotates_the_covariance():
    cameras, point, normal = network()
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    r = q * np.sign(np.linalg.det(q))
    t = np.array([0.5, -2.0, 1.0])
    motion = np.eye(4)
    motion[:3, :3], motion[:3, 3] = r, t
    moved = [sp.Camera(c.K, motion @ c.pose, c.width, c.height) for c in cameras]
    rotated = sp.point_covariance(moved, r @ point + t, r @ normal)
    np.testing.assert_allclose(rotated, r @ sp.point_covariance(cameras, point, normal) @ r.T, rtol=1e-8, atol=1e-18)


def test_worse_noise_model_gives_larger_covariance():
    cameras, point, normal = network()
    base = sp.point_covariance(cameras, point, normal)
    noisy = sp.point_covariance(cameras, point, normal, noise=sp.NoiseModel(gamma=0.1))
    assert np.all(np.linalg.eigvalsh(noisy - base) > 0)


# --- degenerate geometry and errors ---


def test_parallel_rays_give_large_finite_covariance():
    point, normal = np.zeros(3), np.array([0.0, 0.0, 1.0])
    first = sp.Camera(K, sp.look_at_pose(20.0, 50.0, point, 1.0), 640, 480)
    good = sp.Camera(K, sp.look_at_pose(110.0, 50.0, point, 1.0), 640, 480)
    reference = sp.accuracy(sp.point_covariance([first, good], point, normal))
    previous = reference
    for baseline in (1e-3, 1e-6, 1e-9, 0.0):
        pose = sp.look_at_pose(20.0, 50.0, point, 2.0)
        pose[:3, 3] += baseline * pose[:3, 0]
        second = sp.Camera(K, pose, 640, 480)
        cov = sp.point_covariance([first, second], point, normal)
        assert np.all(np.isfinite(cov))
        value = sp.accuracy(cov, "max_eigenvalue")
        assert value >= previous * (1 - 1e-9)
        previous = value
    assert previous > 1e9 * reference


def test_fewer_than_two_views_is_insufficient():
    cameras, point, normal = network()
    for views in ([], cameras[:1]):
        with pytest.raises(ValueError, match="insufficient views"):
            sp.point_covariance(views, point, normal)
        with pytest.raises(ValueError, match="insufficient views"):
            sp.triangulate(views, np.zeros((len(views), 2)))


def test_point_covariance_errors():
    cameras, point, normal = network()
    with pytest.raises(ValueError, match="point must have shape"):
        sp.point_covariance(cameras, point[:2], normal)
    with pytest.raises(ValueError, match="finite"):
        sp.point_covariance(cameras, [np.nan, 0, 0], normal)
    with pytest.raises(ValueError, match="incidence"):
        sp.point_covariance(cameras, point, -normal)  # seen from behind: incidence > 90
    with pytest.raises(TypeError):
        sp.point_covariance([cameras[0], "camera"], point, normal)


def test_accuracy_metrics():
    r, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    cov = r @ np.diag([1.0, 2.0, 5.0]) @ r.T
    assert sp.accuracy(cov) == pytest.approx(np.diag(cov).max())
    assert sp.accuracy(cov, "trace") == pytest.approx(8.0)
    assert sp.accuracy(cov, "max_eigenvalue") == pytest.approx(5.0)
    stack = np.stack([cov, 2 * cov, np.diag([0.1, 0.1, 9.0])])
    # f1 (Eq. 3): the largest diagonal element over all features.
    assert sp.accuracy(stack) == pytest.approx(max(2 * np.diag(cov).max(), 9.0))
    assert sp.accuracy(stack, "max_eigenvalue") == pytest.approx(10.0)
    with pytest.raises(ValueError, match="metric"):
        sp.accuracy(cov, "determinant")
    with pytest.raises(ValueError, match="shape"):
        sp.accuracy(np.zeros((3, 2)))


# --- triangulation ---


def test_triangulation_is_exact_without_noise():
    cameras, point, _ = network(n=5)
    pixels = np.array([c.project(point) for c in cameras])
    np.testing.assert_allclose(sp.triangulate(cameras, pixels), point, atol=1e-10)
    batch = sp.triangulate(cameras, np.stack([pixels, pixels]), variances=np.arange(1.0, 6.0))
    np.testing.assert_allclose(batch, [point, point], atol=1e-10)


def test_triangulation_errors():
    cameras, point, _ = network(n=3)
    pixels = np.array([c.project(point) for c in cameras])
    with pytest.raises(ValueError, match="shape"):
        sp.triangulate(cameras, pixels[:2])
    with pytest.raises(ValueError, match="variances"):
        sp.triangulate(cameras, pixels, variances=[1.0, 1.0])
    with pytest.raises(ValueError, match="variances"):
        sp.triangulate(cameras, pixels, variances=[1.0, -1.0, 1.0])
    pixels[1, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        sp.triangulate(cameras, pixels)
