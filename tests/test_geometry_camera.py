import numpy as np
import pytest

from vgn.camera import DEFAULT_INTRINSIC, CameraIntrinsic, camera_on_sphere, circle_views, random_views
from vgn.geometry import Rotation, Transform, wxyz_to_xyzw, xyzw_to_wxyz


def test_compose_inverse_apply():
    rng = np.random.default_rng(0)
    a = Transform(Rotation.from_quat(rng.normal(size=4)), rng.normal(size=3))
    b = Transform(Rotation.from_quat(rng.normal(size=4)), rng.normal(size=3))
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose((a * b).apply(p), a.apply(b.apply(p)), atol=1e-12)
    np.testing.assert_allclose((a * a.inverse()).as_matrix(), np.eye(4), atol=1e-12)
    np.testing.assert_allclose(Transform.from_matrix(a.as_matrix()).as_matrix(), a.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(Transform.from_list(a.to_list()).as_matrix(), a.as_matrix(), atol=1e-12)


def test_quaternion_orders_are_converted_in_one_place():
    q = Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_quat()  # xyzw
    w = xyzw_to_wxyz(q)
    assert w[0] == pytest.approx(q[3])
    np.testing.assert_allclose(wxyz_to_xyzw(w), q)
    assert np.allclose(Transform(Rotation.from_quat(q)).quat_wxyz, w)


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match="4x4"):
        Transform.from_matrix(np.eye(3))
    with pytest.raises(ValueError, match="7-vector"):
        Transform.from_list([1, 2, 3])


def test_look_at_is_an_opencv_extrinsic():
    eye, center = np.array([0.5, 0.1, 0.6]), np.array([0.15, 0.15, 0.0])
    T_cam_world = Transform.look_at(eye, center)
    np.testing.assert_allclose(T_cam_world.apply(eye), 0, atol=1e-12)
    c = T_cam_world.apply(center)  # the target is straight ahead, on +z
    assert c[2] == pytest.approx(np.linalg.norm(center - eye))
    assert abs(c[0]) < 1e-9 and abs(c[1]) < 1e-9
    # world up appears towards -y (up in the image)
    up = T_cam_world.apply(eye + [0, 0, 0.1]) - T_cam_world.apply(eye)
    assert up[1] < 0


def test_circle_views_match_the_benchmark_scan():
    views = circle_views(0.3, 6)
    assert len(views) == 6
    center = np.array([0.15, 0.15, 0.0])
    for v in views:
        eye = v.inverse().translation
        assert np.linalg.norm(eye - center) == pytest.approx(0.6)
        polar = np.arccos((eye - center)[2] / 0.6)
        assert polar == pytest.approx(np.pi / 6)
    az = sorted(np.arctan2(*(v.inverse().translation - center)[[1, 0]]) % (2 * np.pi) for v in views)
    np.testing.assert_allclose(np.diff(az), np.pi / 3, atol=1e-9)


def test_random_views_ranges():
    rng = np.random.default_rng(1)
    for _ in range(50):
        views = random_views(0.3, rng)
        assert 1 <= len(views) <= 6
        for v in views:
            d = v.inverse().translation - [0.15, 0.15, 0.0]
            r = np.linalg.norm(d)
            assert 0.48 - 1e-9 <= r <= 0.72 + 1e-9
            assert np.arccos(d[2] / r) <= np.pi / 4 + 1e-9
    top = camera_on_sphere([0, 0, 0], 1.0, 0.0, 0.0)
    np.testing.assert_allclose(top.inverse().translation, [0, 0, 1], atol=1e-12)


def test_intrinsic_validation_and_formats():
    assert DEFAULT_INTRINSIC.to_list() == [640, 480, 540.0, 540.0, 320.0, 240.0]
    assert CameraIntrinsic.from_dict(DEFAULT_INTRINSIC.to_dict()) == DEFAULT_INTRINSIC
    with pytest.raises(ValueError, match="focal"):
        CameraIntrinsic(640, 480, 0.0, 540, 320, 240)
