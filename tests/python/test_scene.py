"""Scene from Python: meshes, features, environment, visibility, and the bundled reference object.

References are computed here independently: a numpy segment-triangle test, the pinhole projection
and incidence angles by hand, the bracket's analytic volume.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sensorplan as sp

K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
WIDTH, HEIGHT = 640, 480
END_EPSILON = 1e-4
CENTER = np.array([0.0, 0.0, 0.08])  # the bracket's bounding-box centre: the viewing sphere's


def box(lo, hi):
    """Vertices and outward-wound faces of an axis-aligned box."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[hi[0] if k & 1 else lo[0], hi[1] if k & 2 else lo[1], hi[2] if k & 4 else lo[2]] for k in range(8)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    f = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    return v, f


def look_at(eye, target):
    """Camera-to-world pose, OpenCV axes, x horizontal."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, np.cross(z, x), z, eye
    return pose


def sphere_poses(azimuths, elevations, radius):
    eyes = [
        CENTER + radius * np.array([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)])
        for a, b in zip(np.radians(azimuths), np.radians(elevations), strict=True)
    ]
    return np.array([look_at(e, CENTER) for e in eyes])


def segments_cross(origins, ends, triangles):
    """(N,) bool: segment i crosses a triangle (closed), by signed volumes; an independent reference."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]

    def vol(w, x, y, z):
        return np.einsum("...i,...i->...", np.cross(x - w, y - w), z - w)

    out = np.zeros(len(origins), bool)
    for i, (p, q) in enumerate(zip(origins, ends, strict=True)):
        vp, vq = vol(a, b, c, p), vol(a, b, c, q)
        straddle = (vp * vq <= 0) & ~((vp == 0) & (vq == 0))
        s1, s2, s3 = vol(p, q, a, b), vol(p, q, b, c), vol(p, q, c, a)
        inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
        out[i] = np.any(straddle & inside)
    return out


def shortened(origins, targets):
    d = targets - origins
    return targets - END_EPSILON * d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def bracket():
    return sp.bundled_object("bracket")


@pytest.fixture(scope="module")
def bracket_scene(bracket):
    mesh, features = bracket
    return sp.Scene(mesh, features, sp.Environment(table_height=0.0))


# --------------------------------------------------------------------------------------------- mesh


def test_mesh_from_arrays_round_trips_and_drops_degenerate_triangles():
    v, f = box([0, 0, 0], [1, 2, 3])
    f = np.vstack([f, [[0, 0, 1]]])  # one degenerate triangle
    mesh = sp.Mesh(v, f)
    assert mesh.num_triangles == 12
    assert mesh.dropped_degenerate == 1
    np.testing.assert_allclose(mesh.vertices, v)
    np.testing.assert_array_equal(mesh.faces, f[:12])
    assert mesh.surface_area == pytest.approx(2 * (1 * 2 + 2 * 3 + 1 * 3))
    np.testing.assert_allclose(mesh.bounds, [[0, 0, 0], [1, 2, 3]])
    # Outward normals: each face normal points away from the box centre.
    centroids = v[mesh.faces].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals, centroids - [0.5, 1, 1.5]) > 0)


@pytest.mark.parametrize(
    ("vertices", "faces", "message"),
    [
        ([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [[0, 1, 2]], "vertex 2 is not finite"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]], "out of range"),
        (np.zeros((0, 3)), np.zeros((0, 3), int), "empty"),
        ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], "degenerate"),
    ],
)
def test_mesh_rejects_bad_arrays(vertices, faces, message):
    with pytest.raises(ValueError, match=message):
        sp.Mesh(np.asarray(vertices, float), np.asarray(faces))


def test_mesh_rejects_wrong_shapes():
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        sp.Mesh(np.zeros((3, 2)), np.zeros((1, 3), int))


def test_mesh_load_errors_name_the_file(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match=r"nothere\.stl"):
        sp.Mesh.load(tmp_path / "nothere.stl")
    garbage = tmp_path / "garbage.ply"
    garbage.write_text("not a mesh\n")
    with pytest.raises(ValueError, match=r"garbage\.ply"):
        sp.Mesh.load(garbage)


def test_mesh_load_obj_with_scale(tmp_path: Path):
    v, f = box([0, 0, 0], [1, 1, 1])
    path = tmp_path / "cube.obj"
    path.write_text(
        "".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
    )
    mesh = sp.Mesh.load(path, scale=[0.1, 0.2, 0.3])
    assert mesh.num_triangles == 12
    np.testing.assert_allclose(mesh.bounds, [[0, 0, 0], [0.1, 0.2, 0.3]])


def test_occluded_matches_a_numpy_segment_triangle_test(bracket):
    mesh, _ = bracket
    rng = np.random.default_rng(5)
    lo, hi = mesh.bounds
    centre, half = (lo + hi) / 2, 0.75 * (hi - lo)
    origins = centre + half * rng.uniform(-1, 1, (600, 3))
    targets = centre + half * rng.uniform(-1, 1, (600, 3))
    expected = segments_cross(origins, shortened(origins, targets), mesh.vertices[mesh.faces])
    got = mesh.occluded(origins, targets)
    assert got.dtype == bool
    assert got.shape == (600,)
    assert 100 < expected.sum() < 500  # both outcomes represented
    # No false negatives; a false positive only for a grazing segment (rare at random).
    assert not np.any(expected & ~got)
    assert np.sum(got & ~expected) <= 3
    np.testing.assert_array_equal(mesh.occluded(origins, targets, threads=1), got)


def test_occluded_excludes_the_target_end_and_checks_lengths():
    mesh = sp.Mesh(*box([0, 0, 0], [1, 1, 1]))
    on_top = np.array([[0.5, 0.5, 1.0]])
    assert not mesh.occluded(np.array([[0.5, 0.5, 3.0]]), on_top)[0]
    assert mesh.occluded(np.array([[0.5, 0.5, -3.0]]), on_top)[0]
    with pytest.raises(ValueError, match="differ in length"):
        mesh.occluded(np.zeros((2, 3)), np.zeros((3, 3)))


def test_contains_matches_the_box():
    mesh = sp.Mesh(*box([-1, -2, -3], [1, 2, 3]))
    points = np.random.default_rng(1).uniform(-4, 4, (500, 3))
    inside = np.all(np.abs(points) < [1, 2, 3], axis=1)
    np.testing.assert_array_equal(mesh.contains(points), inside)


def test_transformed_moves_every_vertex():
    v, f = box([0, 0, 0], [1, 1, 1])
    pose = np.eye(4)
    pose[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    pose[:3, 3] = [1, 2, 3]
    np.testing.assert_allclose(sp.Mesh(v, f).transformed(pose).vertices, v @ pose[:3, :3].T + pose[:3, 3])
    with pytest.raises(ValueError, match="rigid"):
        sp.Mesh(v, f).transformed(2 * np.eye(4))


# ----------------------------------------------------------------------------------------- features


def test_features_from_arrays_normalise_and_reject_zero_normals(tmp_path: Path):
    f = sp.Features(np.zeros((2, 3)), [[0, 0, 2], [3, 0, 0]])
    np.testing.assert_allclose(f.normals, [[0, 0, 1], [1, 0, 0]])
    assert len(f) == 2
    with pytest.raises(ValueError, match="zero normal"):
        sp.Features(np.zeros((1, 3)), np.zeros((1, 3)))
    bad = tmp_path / "f.csv"
    bad.write_text("x,y,z,nx,ny,nz\n0,0,0,0,0,0\n")
    with pytest.raises(ValueError, match=r"f\.csv"):
        sp.Features.load(bad)
    with pytest.raises(FileNotFoundError):
        sp.Features.load(tmp_path / "missing.csv")


def test_feature_sampling_is_deterministic_and_spaced(bracket):
    mesh, _ = bracket
    a = sp.Features.sample(mesh, 50, 0.02, seed=3)
    b = sp.Features.sample(mesh, 50, 0.02, seed=3)
    np.testing.assert_array_equal(a.points, b.points)
    d = np.linalg.norm(a.points[:, None] - a.points[None], axis=2)
    assert d[~np.eye(50, dtype=bool)].min() >= 0.02


# ------------------------------------------------------------------------------------- environment


def test_environment_table_and_obstacles():
    wall = sp.Box(center=[0, 0, 1], size=[0.1, 2, 2])
    env = sp.Environment(table_height=0.0, obstacles=[wall])
    np.testing.assert_array_equal(env.contains([[0, 0, -0.1], [0, 0, 1], [1, 0, 1]]), [True, True, False])
    np.testing.assert_array_equal(env.occluded([[-1, 0, 1], [-1, 0, 2.5]], [[1, 0, 1], [1, 0, 2.5]]), [True, False])
    assert env.table_height == 0.0
    assert env.table_box is None
    assert len(env.obstacles) == 1
    with pytest.raises(ValueError, match="not both"):
        sp.Environment(table_height=0.0, table_box=wall)
    with pytest.raises(ValueError, match="sizes > 0"):
        sp.Environment(obstacles=[sp.Box(center=[0, 0, 0], size=[1, 0, 1])])


# -------------------------------------------------------------------------------------- visibility


def slab_and_wall_scene(points, normals, **options):
    v1, f1 = box([-0.1, -0.1, 0], [0.1, 0.1, 0.05])
    v2, f2 = box([0.02, -0.1, 0.05], [0.04, 0.1, 0.15])
    mesh = sp.Mesh(np.vstack([v1, v2]), np.vstack([f1, f2 + 8]))
    return sp.Scene(mesh, sp.Features(np.asarray(points, float), np.asarray(normals, float)), **options)


def test_visibility_hand_built_cases():
    top, beyond = [0, 0, 0.05], [0.07, 0, 0.05]
    scene = slab_and_wall_scene([top, beyond, top], [[0, 0, 1], [0, 0, 1], [1, 0, 0]])
    eye = np.array([-0.5, 0, 0.3])
    away = eye + (eye - top)
    grazing = np.array(top) + 0.6 * np.array([-np.cos(np.radians(5)), 0, np.sin(np.radians(5))])
    poses = np.array([look_at(eye, top), look_at(eye, away), look_at(grazing, top)])
    visible, incidence = scene.visibility(poses, K, WIDTH, HEIGHT)
    assert visible.shape == incidence.shape == (3, 3)
    # Camera 0: visible; hidden by the wall; back-facing.
    np.testing.assert_array_equal(visible[0], [True, False, False])
    np.testing.assert_allclose(
        incidence[0, [0, 2]], [np.degrees(np.arctan2(0.5, 0.25)), 180 - np.degrees(np.arctan2(0.25, 0.5))]
    )
    assert not visible[1].any()  # everything behind the camera
    assert incidence[2, 0] == pytest.approx(85.0)  # grazing: beyond max_incidence = 80
    assert not visible[2, 0]
    wide = slab_and_wall_scene([top], [[0, 0, 1]], max_incidence=86.0)
    assert wide.visibility(poses[2:], K, WIDTH, HEIGHT)[0][0, 0]


def test_visibility_rejects_bad_cameras_and_options():
    scene = slab_and_wall_scene([[0, 0, 0.05]], [[0, 0, 1]])
    pose = look_at([-0.5, 0, 0.3], [0, 0, 0.05])
    with pytest.raises(ValueError, match="K must be"):
        scene.visibility(pose[None], K + [[0, 1, 0], [0, 0, 0], [0, 0, 0]], WIDTH, HEIGHT)
    with pytest.raises(ValueError, match=r"\(n, 4, 4\)"):
        scene.visibility(pose, K, WIDTH, HEIGHT)
    with pytest.raises(ValueError, match="width"):
        scene.visibility(pose[None], K, 0, HEIGHT)
    with pytest.raises(ValueError, match="max_incidence"):
        slab_and_wall_scene([[0, 0, 0.05]], [[0, 0, 1]], max_incidence=95.0)


def test_bracket_visibility_matches_an_independent_evaluation(bracket_scene):
    features = bracket_scene.features
    az, el = np.meshgrid(np.arange(0, 360, 30), np.arange(10, 90, 20))
    poses = sphere_poses(az.ravel(), el.ravel(), 0.5)
    visible, incidence = bracket_scene.visibility(poses, K, WIDTH, HEIGHT)
    one_thread = bracket_scene.visibility(poses, K, WIDTH, HEIGHT, threads=1)
    np.testing.assert_array_equal(one_thread[0], visible)
    triangles = bracket_scene.object.vertices[bracket_scene.object.faces]
    p, n = features.points, features.normals
    for i, pose in enumerate(poses):
        eye = pose[:3, 3]
        to_eye = eye - p
        inc = np.degrees(np.arccos(np.einsum("ij,ij->i", to_eye / np.linalg.norm(to_eye, axis=1)[:, None], n)))
        pc = (p - eye) @ pose[:3, :3]
        u, v = 800 * pc[:, 0] / pc[:, 2] + 320, 800 * pc[:, 1] / pc[:, 2] + 240
        cheap = (pc[:, 2] > 0) & (u >= 0) & (u <= WIDTH) & (v >= 0) & (v <= HEIGHT) & (inc <= 80)
        eyes = np.repeat(eye[None], len(p), axis=0)
        blocked = segments_cross(eyes[cheap], shortened(eyes[cheap], p[cheap]), triangles)
        expected = cheap.copy()
        expected[cheap] = ~blocked
        np.testing.assert_allclose(incidence[i], inc, atol=1e-9)
        np.testing.assert_array_equal(visible[i], expected, err_msg=f"camera {i}")


def test_position_blocked(bracket_scene):
    points = [[0, 0, -0.01], [-0.08, 0, 0.12], [0, 0, 0.12], [0.3, 0.3, 0.3]]
    np.testing.assert_array_equal(bracket_scene.position_blocked(points), [True, True, False, False])


# ------------------------------------------------------------------------------ the reference object


def test_reference_object_is_a_closed_part_of_the_stated_size(bracket):
    mesh, features = bracket
    assert 1000 <= mesh.num_triangles <= 5000
    assert mesh.dropped_degenerate == 0
    np.testing.assert_allclose(mesh.bounds, [[-0.096, -0.064, 0.0], [0.096, 0.064, 0.16]], atol=1e-7)
    # Closed and consistently oriented: every directed edge once, and its reverse once.
    f = mesh.faces
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 1)
    assert set(map(tuple, unique)) == set(map(tuple, unique[:, ::-1]))
    # Volume (divergence theorem) against the design, scaled by 0.8: plate + upright - step - pocket.
    a, b, c = (mesh.vertices[f[:, k]] for k in range(3))
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    design = 0.24 * 0.16 * 0.05 + 0.04 * 0.16 * 0.15 - 0.07 * 0.16 * 0.025 - 0.05 * 0.06 * 0.03
    assert volume == pytest.approx(0.8**3 * design, rel=1e-6)
    assert 30 <= len(features) <= 50


def test_reference_features_lie_on_faces_with_their_normals(bracket):
    mesh, features = bracket
    tri = mesh.vertices[mesh.faces]
    normals = mesh.face_normals
    for j, (p, n) in enumerate(zip(features.points, features.normals, strict=True)):
        # Triangles in the feature's plane with the feature's normal, containing it (barycentric);
        # the tolerance is assimp's single precision.
        same = (np.abs(np.einsum("ij,ij->i", p - tri[:, 0], normals)) < 1e-7) & np.all(np.isclose(normals, n), axis=1)
        e1, e2, w = tri[same, 1] - tri[same, 0], tri[same, 2] - tri[same, 0], p - tri[same, 0]
        d11, d12, d22 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
        w1, w2 = (w * e1).sum(1), (w * e2).sum(1)
        den = d11 * d22 - d12**2
        s, t = (d22 * w1 - d12 * w2) / den, (d11 * w2 - d12 * w1) / den
        on_face = (s >= -1e-6) & (t >= -1e-6) & (s + t <= 1 + 1e-6)
        assert np.any(on_face), f"feature {j} is not on a face with its normal"
    # On several faces: at least eight distinct planes.
    planes = {(tuple(n), round(float(n @ p), 6)) for p, n in zip(features.points, features.normals, strict=True)}
    assert len(planes) >= 8


@pytest.mark.parametrize("radius", [0.45, 0.6])
def test_reference_object_self_occlusion_and_a_common_view_region(bracket, radius):
    # As the paper scenario sees it (an image margin of 10 px), from its sphere and a larger one.
    mesh, features = bracket
    scene = sp.Scene(mesh, features, sp.Environment(table_height=0.0), image_margin=10.0)
    az, el = np.meshgrid(np.arange(0, 360, 5), np.arange(5, 90, 5))
    az, el = az.ravel(), el.ravel()
    visible, incidence = scene.visibility(sphere_poses(az, el, radius), K, WIDTH, HEIGHT)
    # Self-occlusion: features that face the camera within max_incidence yet are hidden by the part.
    facing = incidence <= 80
    hidden = (facing & ~visible).sum(axis=0) / facing.sum(axis=0)
    assert np.sum(hidden >= 0.25) >= 5, hidden
    # A region of the upper hemisphere from which every feature is seen: several neighbouring
    # directions, so that a plan can take all its pictures from nearly one place.
    everything = visible.all(axis=1)
    assert everything.sum() >= 10
    assert np.ptp(az[everything]) <= 60
    assert np.ptp(el[everything]) <= 40
    # ... and no direction sees everything outside it (the features are not all on one face).
    assert visible.sum(axis=1).min() < 10


# -------------------------------------------------------------------------------- robot collision

UR5_HOME = [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]  # Universal Robots' "home": the arm upright


def yaw_pose(xyz, yaw):
    pose = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    pose[:3, 3] = xyz
    return pose


def paper_scene(bracket):
    """The paper scenario's layout (data/scenarios/paper.toml): the bracket on a table box."""
    scenario = sp.Scenario.default()
    mesh, features = bracket
    pose = yaw_pose(scenario.object.pose.xyz, scenario.object.pose.rpy[2])
    table = scenario.environment.table
    top = table.height
    box_table = sp.Box(center=[*table.center, top - table.thickness / 2], size=[*table.size, table.thickness])
    return sp.Scene(mesh.transformed(pose), features.transformed(pose), sp.Environment(table_box=box_table))


def test_bundled_robots_at_home_are_collision_free(bracket):
    scene = paper_scene(bracket)
    puma = sp.Robot.bundled("puma560")
    assert sp.RobotCollision(puma, scene).first_contact(sp.Scenario.default().robot.home) is None
    assert sp.RobotCollision(sp.Robot.bundled("ur5"), scene).first_contact(UR5_HOME) is None
    assert sp.RobotCollision(puma, scene).num_shapes == 12


def test_a_link_through_the_table(bracket):
    mesh, features = bracket
    far = yaw_pose([2.0, 0.0, 0.0], 0.0)  # the object out of reach
    puma = sp.Robot.bundled("puma560")
    home = sp.Scenario.default().robot.home
    # The shoulder (link_1: a cylinder about z = 0.6718, 0.18 m long) crosses a table top at 0.65 m;
    # the base pedestal below it stands on the table and may.
    scene = sp.Scene(mesh.transformed(far), features.transformed(far), sp.Environment(table_height=0.65))
    assert sp.RobotCollision(puma, scene).first_contact(home) == {"shape": 1, "link": "link_1", "obstacle": "table"}
    low = sp.Scene(mesh.transformed(far), features.transformed(far), sp.Environment(table_height=0.5))
    assert sp.RobotCollision(puma, low).first_contact(home) is None
    assert sp.RobotCollision(puma, low, table_contact_links=()).first_contact(home)["link"] == "base_link"


def test_a_link_inside_the_objects_bounding_box_but_clear_of_it(bracket):
    mesh, features = bracket
    puma = sp.Robot.bundled("puma560")
    home = np.array(sp.Scenario.default().robot.home)
    camera = puma.link_frames(home)[puma.link_names.index("camera_link")][:3, 3]

    def bracket_with(point_in_object_frame):
        # The bracket turned by 180 degrees and placed so that the camera is at the given point.
        pose = yaw_pose([0, 0, 0], np.pi)
        pose[:3, 3] = camera - pose[:3, :3] @ point_in_object_frame
        return sp.Scene(mesh.transformed(pose), features.transformed(pose))

    # Above the base plate (top at z = 0.04), between the upright (x < -0.064) and the step.
    notch = bracket_with(np.array([0.032, 0.0, 0.104]))
    lo, hi = notch.object.bounds
    assert np.all((camera > lo) & (camera < hi))
    assert not sp.RobotCollision(puma, notch).in_collision(home)
    # Inside the base plate: a collision.
    inside = bracket_with(np.array([0.032, 0.0, 0.02]))
    assert sp.RobotCollision(puma, inside).first_contact(home)["obstacle"] == "object"


def test_robot_collision_batch_and_errors(bracket):
    scene = paper_scene(bracket)
    puma = sp.Robot.bundled("puma560")
    collision = sp.RobotCollision(puma, scene)
    qs = np.random.default_rng(2).uniform(puma.lower, puma.upper, (200, puma.dof))
    batch = collision.in_collision(qs)
    assert batch.shape == (200,)
    assert 0 < batch.sum() < 200
    np.testing.assert_array_equal(batch, [collision.in_collision(q) for q in qs])
    np.testing.assert_array_equal(collision.in_collision(qs, threads=1), batch)
    np.testing.assert_array_equal(batch, [collision.in_collision_frames(puma.link_frames(q)) for q in qs])
    with pytest.raises(ValueError, match="configurations must have shape"):
        collision.in_collision(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="5 values, the robot has 6 joints"):
        collision.in_collision(np.zeros(5))
    with pytest.raises(ValueError, match="link frames"):
        collision.in_collision_frames(np.zeros((3, 4)))


def test_visibility_takes_camera_objects(bracket_scene):
    poses = sphere_poses([300.0, 120.0, 45.0], [45.0, 30.0, 70.0], 0.45)
    cameras = [sp.Camera(K, pose, WIDTH, HEIGHT) for pose in poses]
    from_cameras = bracket_scene.visibility(cameras)
    from_arrays = bracket_scene.visibility(poses, K, WIDTH, HEIGHT)
    np.testing.assert_array_equal(from_cameras[0], from_arrays[0])
    np.testing.assert_array_equal(from_cameras[1], from_arrays[1])
    assert from_cameras[0][0].all()  # azimuth 300, elevation 45: inside the common region
