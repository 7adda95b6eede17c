import numpy as np
import pytest

import sensorplan as sp

K = np.array([[700.0, 0.0, 310.0], [0.0, 650.0, 250.0], [0.0, 0.0, 1.0]])


def rotation(axis, angle):
    """Rodrigues' formula, independent of the library."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * x + (1 - np.cos(angle)) * x @ x


def pose_matrix(r, t):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, t
    return m


@pytest.fixture
def camera():
    return sp.Camera(K, pose_matrix(rotation([1, 2, -0.5], 0.7), [0.3, -0.2, 1.5]), 640, 480)


def test_projection_matches_hand_computation(camera):
    r, t = camera.pose[:3, :3], camera.pose[:3, 3]
    local = np.array([[0.1, -0.2, 1.0], [-0.4, 0.3, 2.5], [0.0, 0.0, 0.7], [0.2, 0.1, -1.0]])
    points = t + local @ r.T + np.array([1e-3, -2e-3, 5e-4])  # three in front, one behind
    pc = (points - t) @ r  # R^T (p - t), row by row
    expected = np.column_stack([700 * pc[:, 0] / pc[:, 2] + 310, 650 * pc[:, 1] / pc[:, 2] + 250])
    in_front = pc[:, 2] > 0
    assert in_front.any()
    assert not in_front.all()
    np.testing.assert_allclose(camera.project(points)[in_front], expected[in_front], rtol=1e-12)
    assert np.all(np.isnan(camera.project(points)[~in_front]))
    np.testing.assert_allclose(camera.depth(points), pc[:, 2], rtol=1e-12)


def test_projection_by_hand_at_the_origin():
    cam = sp.Camera(np.array([[800.0, 0, 320], [0, 800.0, 240], [0, 0, 1]]), np.eye(4), 640, 480)
    np.testing.assert_allclose(cam.project([0.1, -0.2, 2.0]), [360.0, 160.0], rtol=1e-14)
    assert cam.project([[0.1, -0.2, 2.0]]).shape == (1, 2)
    assert np.all(np.isnan(cam.project([0.0, 0.0, -1.0])))


def test_jacobian_matches_central_differences(camera):
    rng = np.random.default_rng(7)
    points = camera.pose[:3, :3] @ np.array([0.2, -0.1, 1.0]) + camera.position + rng.normal(0, 0.1, (5, 3))
    analytic = camera.projection_jacobian(points)
    assert analytic.shape == (5, 2, 3)
    h = 1e-6
    for j in range(3):
        dp = np.zeros(3)
        dp[j] = h
        numeric = (camera.project(points + dp) - camera.project(points - dp)) / (2 * h)
        np.testing.assert_allclose(analytic[:, :, j], numeric, rtol=1e-6, atol=1e-6)
    assert camera.projection_jacobian(points[0]).shape == (2, 3)


def test_properties(camera):
    np.testing.assert_allclose(camera.K, K)
    np.testing.assert_allclose(camera.position, [0.3, -0.2, 1.5])
    np.testing.assert_allclose(camera.optical_axis, rotation([1, 2, -0.5], 0.7)[:, 2], atol=1e-15)
    assert (camera.width, camera.height) == (640, 480)
    assert camera.intrinsics.fx == 700.0
    same = sp.Camera(sp.Intrinsics(fx=700, fy=650, cx=310, cy=250), camera.pose)
    np.testing.assert_allclose(same.project([0.0, 0.0, 0.0]), camera.project([0.0, 0.0, 0.0]))


def test_in_image():
    cam = sp.Camera(np.array([[800.0, 0, 320], [0, 800.0, 240], [0, 0, 1]]), np.eye(4), 640, 480)
    np.testing.assert_array_equal(cam.in_image([[0, 0], [640, 480], [641, 10], [-1, 5]]), [True, True, False, False])
    assert cam.in_image([5.0, 5.0]) is True
    assert cam.in_image([5.0, 5.0], margin=10) is False


@pytest.mark.parametrize(
    ("k", "pose", "match"),
    [
        (np.eye(2), np.eye(4), "K must have shape"),
        (np.array([[800.0, 1, 320], [0, 800, 240], [0, 0, 1]]), np.eye(4), "skew"),
        (np.array([[-800.0, 0, 320], [0, 800, 240], [0, 0, 1]]), np.eye(4), "fx"),
        (K, np.diag([1.0, 1.0, -1.0, 1.0]), "rotation"),
        (K, np.eye(3), "pose must have shape"),
        (K, np.full((4, 4), np.nan), "finite"),
    ],
)
def test_bad_cameras_are_value_errors(k, pose, match):
    with pytest.raises(ValueError, match=match):
        sp.Camera(k, pose, 640, 480)


def test_bad_points_are_value_errors(camera):
    with pytest.raises(ValueError, match="shape"):
        camera.project(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="finite"):
        camera.project([np.nan, 0.0, 1.0])


def test_viewing_sphere_points_at_analytic_positions():
    c = np.array([0.5, -0.25, 1.0])
    np.testing.assert_allclose(sp.viewing_sphere_point(0, 0, c, 2.0), c + [2, 0, 0], atol=1e-15)
    np.testing.assert_allclose(sp.viewing_sphere_point(90, 0, c, 2.0), c + [0, 2, 0], atol=1e-15)
    np.testing.assert_allclose(sp.viewing_sphere_point(10, 90, c, 2.0), c + [0, 0, 2], atol=1e-15)
    np.testing.assert_allclose(sp.viewing_sphere_point(10, -90, c, 2.0), c + [0, 0, -2], atol=1e-15)
    s = np.sqrt(6) / 2  # 2 cos 30 cos 45
    np.testing.assert_allclose(sp.viewing_sphere_point(45, 30, c, 2.0), c + [s, s, 1.0], atol=1e-15)
    np.testing.assert_allclose(sp.viewing_sphere_point(-135, 30, c, 2.0), c + [-s, -s, 1.0], atol=1e-15)


@pytest.mark.parametrize("alpha", [-120.0, 0.0, 45.0, 200.0])
@pytest.mark.parametrize("beta", [-80.0, 0.0, 30.0, 90.0])
def test_look_at_frame(alpha, beta):
    c = np.array([0.1, 0.2, 0.3])
    pose = sp.look_at_pose(alpha, beta, c, 1.5)
    r, t = pose[:3, :3], pose[:3, 3]
    np.testing.assert_allclose(pose[3], [0, 0, 0, 1])
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(t, sp.viewing_sphere_point(alpha, beta, c, 1.5), atol=1e-12)
    np.testing.assert_allclose(r[:, 2], (c - t) / np.linalg.norm(c - t), atol=1e-12)  # z toward the centre
    assert abs(r[2, 0]) < 1e-12  # x horizontal: the roll is left to the IK


def test_equatorial_camera_has_opencv_y_down():
    for alpha in (0.0, 90.0, 250.0):
        r = sp.look_at_pose(alpha, 0.0, [0, 0, 0], 1.0)[:3, :3]
        np.testing.assert_allclose(r[:, 1], [0, 0, -1], atol=1e-12)
    cam = sp.Camera(K, sp.look_at_pose(30.0, 0.0, [0, 0, 0], 1.0), 640, 480)
    assert cam.project([0.0, 0.0, 0.1])[1] < 250.0  # above the centre is up in the image


def test_look_at_rejects_bad_radius():
    with pytest.raises(ValueError, match="radius"):
        sp.look_at_pose(0, 0, [0, 0, 0], 0.0)
    with pytest.raises(ValueError, match="center"):
        sp.look_at_pose(0, 0, [0, 0], 1.0)
