"""The SE(3) logarithm and exponential, and the displacement's body Jacobian."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.controllers.twist import screw_to_move
from pipeline.geometry import displacement_to_pose
from pipeline.tracking.screw import displacement_body_jacobian, exp_screw, screw_of_pose


@pytest.mark.parametrize("angle_rad", [0.0, 1e-7, 1e-5, 1e-3, 0.3, 1.5, 2.9, 3.1])
def test_log_and_exp_invert_each_other_and_match_screw_to_move(angle_rad):
    rng = np.random.default_rng(int(angle_rad * 1e7) % 1000)
    for _ in range(20):
        axis = rng.standard_normal(3)
        xi = np.concatenate([rng.standard_normal(3) * 40.0, axis / np.linalg.norm(axis) * angle_rad])
        pose = exp_screw(xi)
        assert np.allclose(pose.as_matrix(), screw_to_move(xi).as_matrix(), atol=1e-12)
        assert np.allclose(screw_of_pose(pose), xi, atol=1e-9)


def test_the_body_jacobian_is_the_derivative_of_the_displacement():
    rng = np.random.default_rng(4)
    for center in (0.0, 550.0, 750.0):
        for _ in range(10):
            p = rng.standard_normal(6) * [10, 10, 10, 8, 8, 8]
            rate = rng.standard_normal(6) * [20, 20, 20, 5, 5, 5]
            h = 1e-6
            numeric = screw_of_pose(
                displacement_to_pose(p - h * rate, center).inverse() @ displacement_to_pose(p + h * rate, center)
            ) / (2 * h)
            assert np.allclose(displacement_body_jacobian(p, rate, center), numeric, rtol=1e-6, atol=1e-6)
