"""The robust windows law: IRLS against outliers, windows' looks, stereo depths, and servoing the
cylinder head back to its reference with and without a plate over part of it."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.camera import CameraConfig, SensorModel, StereoRig
from pipeline.controllers.windows import (
    MIN_DISSIMILARITY,
    NEAR_FIXED_POINT_PX,
    RobustWindows,
    WindowsModelConfig,
    appearance_weights,
    robust_screw,
)
from pipeline.errors import DescriptorError
from pipeline.geometry import displacement_to_pose, pose_to_displacement
from pipeline.perturbations import OccluderConfig, PerturbationConfig
from pipeline.perturbations.scene import perturbed_scene
from pipeline.robots.sim import SimRobot
from pipeline.scenes.cylinder_head import CylinderHead, CylinderHeadScene
from pipeline.servo.loop import place_robot, run_trial
from pipeline.servo.settings import ServoConfig

RIG = StereoRig.from_config(CameraConfig())
CENTER_MM = 550.0
SCENE_CFG = CylinderHeadScene(kind="cylinder_head")
QUIET = SensorModel(noise_std_grey=0.0, gain_std=0.0, offset_std_grey=0.0)


def _cfg(**kw) -> WindowsModelConfig:
    base = {"controller": "windows", "dataset": "x", "highpass_px": 3.0, "interaction": "mean", "light_variants": 0}
    return WindowsModelConfig(**{**base, **kw})


def _plated_scene():
    """The cylinder head with a disc fixed 300 mm from the camera over 30 % of its image."""
    plate = OccluderConfig(
        seed=31,
        fraction=0.3,
        shape="disc",
        distance_mm=300.0,
        grey=90.0,
        motion="fixed",
        move_start_s=1,
        move_duration_s=2,
    )
    return perturbed_scene(
        SCENE_CFG, PerturbationConfig(occluder=plate, defects=None, lighting=None, start=None), RIG, "t"
    )


@pytest.fixture(scope="module")
def scene():
    return CylinderHead(SCENE_CFG)


@pytest.fixture(scope="module")
def law(scene):
    reference = displacement_to_pose(np.zeros(6), CENTER_MM)
    robot = SimRobot(scene, RIG, SensorModel(2.0, 0.02, 2.0), 0.0, 0.0, seed=5)
    frames = [dict(robot.capture().images) for _ in range(8)]
    depths = {c: scene.depth_mm(RIG.camera, reference @ RIG.camera_in_rig(c)) for c in ("left", "right")}
    return RobustWindows.from_reference(frames, RIG, depths, _cfg(), stage="fine")


def test_irls_recovers_the_motion_under_a_third_of_outliers():
    rng = np.random.default_rng(0)
    big_l = rng.normal(size=(60, 2, 6))
    delta = np.array([0.5, -0.3, 0.2, 0.01, -0.02, 0.005])
    e = big_l @ delta + rng.normal(scale=0.01, size=(60, 2))
    bad = rng.choice(60, 20, replace=False)
    e[bad] += rng.normal(scale=3.0, size=(20, 2))  # windows that matched something else
    plain = np.linalg.lstsq(big_l.reshape(-1, 6), e.ravel(), rcond=None)[0]
    robust, w, scale, _residual = robust_screw(e, big_l, min_scale_px=0.01)
    assert np.abs(robust - delta).max() < 0.01 < np.abs(plain - delta).max()
    assert (w[bad] == 0).all() and (w[np.setdiff1d(np.arange(60), bad)] > 0).all()
    assert scale == pytest.approx(0.01 * 1.4826, rel=0.6)


def test_too_few_windows_that_agree_end_the_measurement():
    big_l = np.random.default_rng(1).normal(size=(3, 2, 6))
    with pytest.raises(DescriptorError, match="windows"):
        robust_screw(np.zeros((3, 2)), big_l, 0.1)


def test_a_window_that_no_longer_looks_like_its_template_loses_its_weight():
    dissimilarity = np.full(6, 0.001)
    w = appearance_weights(np.array([0.999, 0.998, 0.999, 0.997, 0.95, 0.80]), dissimilarity, 6.0)
    assert (w[:4] > 0.8).all() and (w[4:] == 0).all()
    # when every window changed alike (a light), the lower quartile sets the scale
    w = appearance_weights(np.full(6, 0.97), dissimilarity, 6.0)
    assert (w > 0.9).all()
    assert (appearance_weights(np.array([0.5]), dissimilarity[:1], 0.0) == 1).all()
    assert MIN_DISSIMILARITY > 0


def test_windows_depths_come_from_the_stereo_pair(law, scene):
    reference = displacement_to_pose(np.zeros(6), CENTER_MM)
    for c in law.cameras:
        win = law._windows[c]
        depth = scene.depth_mm(RIG.camera, reference @ RIG.camera_in_rig(c))
        at = np.rint(win.desired_px).astype(int)
        truth = depth[at[:, 1], at[:, 0]]
        assert len(win.depths_mm) >= 20
        assert np.median(np.abs(win.depths_mm / truth - 1)) < 0.05


def _servo(law, scene, start, moves=25, seed=3):
    robot = SimRobot(scene, RIG, QUIET, 0.0, 0.0, seed=seed)
    robot.move_relative(displacement_to_pose(start, CENTER_MM))
    cfg = ServoConfig(max_moves=moves, run_to_max_moves=True, min_agreement=0.4)
    result = run_trial(robot, law, cfg, CENTER_MM)
    return result, pose_to_displacement(robot.true_pose, CENTER_MM), law.agreement(result.steps[-1].measurement)


def test_the_law_brings_the_rig_back_to_the_reference(law, scene):
    result, final, agreement = _servo(law, scene, np.array([3.0, -2.0, 2.5, 1.5, -1.0, 1.2]))
    assert result.status == "converged"
    assert np.abs(final[:3]).max() < 0.1 and np.abs(final[3:]).max() < 0.05
    assert agreement > 0.9


def test_a_plate_over_a_third_of_the_view_does_not_move_the_end(law, scene):
    occluded = _plated_scene()
    result, final, agreement = _servo(law, occluded, np.array([3.0, -2.0, 2.5, 1.5, -1.0, 1.2]))
    assert result.status == "converged"
    assert np.abs(final[:3]).max() < 0.15 and np.abs(final[3:]).max() < 0.08
    assert 0.4 < agreement < 0.9  # the windows under the plate are lost or weigh nothing
    # and with the plate already in the reference the law drops the windows it hides
    robot = SimRobot(occluded, RIG, SensorModel(2.0, 0.02, 2.0), 0.0, 0.0, seed=7)
    seen = law.with_reference([dict(robot.capture().images) for _ in range(4)])
    assert sum(seen.window_counts.values()) < sum(law.window_counts.values())
    result, final, agreement = _servo(seen, occluded, np.array([3.0, -2.0, 2.5, 1.5, -1.0, 1.2]))
    assert result.status == "converged" and agreement > 0.9
    assert np.abs(final[:3]).max() < 0.15 and np.abs(final[3:]).max() < 0.08


def test_a_window_found_at_a_twin_of_its_patch_is_not_globally_matched():
    """Two copies of a patch: searched over the whole image, each window's best match is its own
    copy, not the twin the local search may have settled on."""
    from pipeline.controllers.global_match import globally_matched

    rng = np.random.default_rng(4)
    patch = rng.normal(size=(16, 16)).astype(np.float32)
    image = rng.normal(scale=0.05, size=(64, 96)).astype(np.float32)
    image[10:26, 10:26] += patch
    image[10:26, 60:76] += 0.9 * patch + rng.normal(scale=0.2, size=(16, 16)).astype(np.float32)
    own, twin = np.array([10 + 7.5, 10 + 7.5]), np.array([60 + 7.5, 10 + 7.5])
    points = np.array([own, twin, [np.nan, np.nan]])
    assert globally_matched(image, np.stack([patch] * 3), points, 2.0).tolist() == [True, False, False]


def test_the_law_locked_a_period_of_the_part_away_ends_aliased_not_converged(law, scene):
    """A rig 100 mm along x sees the next chamber where each chamber was: enough windows agree
    (not ``changed``), but few are found there again over the whole image."""
    robot = SimRobot(scene, RIG, QUIET, 0.0, 0.0, seed=3)
    at_reference = law.measure(robot.capture())
    assert law.global_match(at_reference, 2.0) == 1.0
    robot.move_relative(displacement_to_pose(np.array([100.0, 0, 0, 0, 0, 0]), CENTER_MM))
    aliased = law.measure(robot.capture())
    assert law.agreement(aliased) >= 0.4
    assert law.global_match(aliased, 2.0) < 0.85
    cfg = ServoConfig(max_moves=3, run_to_max_moves=True, min_agreement=0.4, min_global_match=0.85)
    result = run_trial(robot, law, cfg, CENTER_MM)
    assert result.status == "aliased" and "repeat of the part's pattern" in result.reason
    assert abs(pose_to_displacement(robot.true_pose, CENTER_MM)[0] - 100.0) < 2.0


def test_near_the_end_the_windows_overlapping_a_lost_one_get_no_weight(law, scene):
    """Under a plate, the windows beside those it hides are left out near the fixed point (a
    sub-pixel bias each), and only those; far from it (over a pixel) every window counts."""
    occluded = _plated_scene()
    margin = RobustWindows(law._windows, RIG, law.depth_maps_mm, _cfg(outlier_margin_px=16.0), stage="fine")
    near_end = np.array([0.05, -0.03, 0.04, 0.01, -0.01, 0.01])
    far = np.array([6.0, -5.0, 4.0, 2.0, -1.5, 1.0])
    for start in (near_end, far):
        robot = SimRobot(occluded, RIG, QUIET, 0.0, 0.0, seed=3)
        place_robot(robot, start, CENTER_MM)
        frame = robot.capture()
        plain, masked = law.measure(frame), margin.measure(frame)
        weights, found = plain.details["weights"], plain.details["found"]
        bad = ~found | (weights == 0)  # every window is searched this near the reference
        near = margin.near(bad, 16.0) & (weights > 0)
        assert near.any() and (weights > 0).sum() > near.sum() + 6
        if start is near_end:
            assert plain.mean_offset < NEAR_FIXED_POINT_PX
            assert np.array_equal(masked.details["weights"] == 0, bad | near)
            # the neighbours left out still agree: the share is the plain fit's, not less
            assert margin.agreement(masked) >= law.agreement(plain) - 0.01
            assert masked.details["agree"][near].all()
        else:
            assert plain.mean_offset > NEAR_FIXED_POINT_PX
            assert np.array_equal(masked.details["weights"], weights)
