import numpy as np
import pytest

from pipeline.controllers.interaction import normalised_coordinates, point_interaction_matrix
from pipeline.controllers.twist import screw_to_move
from pipeline.errors import ControllerError


def test_point_interaction_matrix_of_a_known_point():
    # x = 0.1, y = -0.2, Z = 500 mm, worked by hand from L_x = [[-1/Z, 0, x/Z, xy, -(1+x²), y],
    # [0, -1/Z, y/Z, 1+y², -xy, -x]]
    l = point_interaction_matrix([[0.1, -0.2]], [500.0])
    expected = np.array(
        [
            [-0.002, 0.0, 0.0002, -0.02, -1.01, -0.2],
            [0.0, -0.002, -0.0004, 1.04, 0.02, -0.1],
        ]
    )
    np.testing.assert_allclose(l, expected, rtol=0, atol=1e-15)


def test_interaction_matrix_predicts_the_motion_of_a_projected_point():
    # Independent check: move the camera by a small body screw and project the point again.
    point_cam = np.array([80.0, -45.0, 620.0])
    xy = point_cam[:2] / point_cam[2]
    l = point_interaction_matrix([xy], [point_cam[2]])
    rng = np.random.default_rng(3)
    for _ in range(5):
        screw = np.concatenate([rng.normal(0, 1.0, 3), rng.normal(0, 1e-3, 3)])  # mm, rad
        h = 1e-4
        moved = screw_to_move(h * screw).inverse().apply(point_cam)  # the point seen from the moved camera
        rate = (moved[:2] / moved[2] - xy) / h
        np.testing.assert_allclose(rate, l @ screw, rtol=1e-3, atol=1e-9)


def test_rows_alternate_x_and_y_per_point():
    xy = np.array([[0.1, 0.2], [-0.3, 0.05], [0.0, -0.1]])
    z = np.array([400.0, 500.0, 900.0])
    l = point_interaction_matrix(xy, z)
    assert l.shape == (6, 6)
    for i in range(3):
        np.testing.assert_array_equal(l[2 * i : 2 * i + 2], point_interaction_matrix(xy[i : i + 1], z[i : i + 1]))


def test_normalised_coordinates_invert_the_intrinsics():
    k = np.array([[150.0, 0.0, 63.5], [0.0, 160.0, 60.0], [0.0, 0.0, 1.0]])
    xy = normalised_coordinates([[63.5, 60.0], [213.5, 220.0]], k)
    np.testing.assert_allclose(xy, [[0.0, 0.0], [1.0, 1.0]])


@pytest.mark.parametrize(
    "xy, z, message",
    [
        ([[0.1, 0.2]], [-10.0], "in front of the camera"),
        ([[0.1, 0.2]], [np.nan], "in front of the camera"),
        ([[0.1, 0.2], [0.0, 0.0]], [500.0], "need 2 depths"),
        ([0.1, 0.2], [500.0], "shape"),
    ],
)
def test_bad_points_or_depths_are_clear_errors(xy, z, message):
    with pytest.raises(ControllerError, match=message):
        point_interaction_matrix(xy, z)


def test_bad_intrinsics_are_a_clear_error():
    with pytest.raises(ControllerError, match="3 × 3"):
        normalised_coordinates([[1.0, 2.0]], np.eye(2))
