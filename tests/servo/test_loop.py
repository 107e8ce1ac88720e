import json

import numpy as np
import pytest
from conftest import tiny_params_dict

from pipeline.config import parse_params
from pipeline.controllers.neural import NeuralPositioner
from pipeline.model import PoseRegressor
from pipeline.robots.backends import RobotSettings, build_robot
from pipeline.servo.loop import TrialResult, place_robot, run_trial
from pipeline.servo.settings import ServoConfig


@pytest.fixture(scope="module")
def positioner(trained_points4):
    params = parse_params(tiny_params_dict())
    reg = PoseRegressor.load(trained_points4 / "data/models/points4_points")
    return params, NeuralPositioner.from_regressor(reg, params.descriptor("points"))


def test_one_servo_trial_converges(positioner):
    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
    )
    start = np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5])
    place_robot(robot, start, 750.0)
    result = run_trial(robot, pos, ServoConfig(), 750.0)
    assert result.status == "converged", result.reason
    err = result.final_error
    assert np.abs(err[:3]).max() < 3.0, err  # mm, from ~50 mm away
    assert np.abs(err[3:]).max() < 0.3, err  # deg
    assert result.steps[-1].image_error < 0.5
    assert result.movements <= 10
    # the image error shrinks by more than an order of magnitude on the first move
    assert result.steps[1].image_error < 0.1 * result.steps[0].image_error


def test_a_start_without_the_object_is_no_start_not_a_crash(positioner):
    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 12, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([400.0, 0, 0, 0, 0, 0]), 750.0)  # all dots out of view
    result = run_trial(robot, pos, ServoConfig(), 750.0)
    assert result.status == "no_start" and "object lost" in result.reason
    assert len(result.steps) == 1


def test_no_view_at_the_start_is_no_start_not_a_crash(positioner):
    """A pose with part of the scene behind the camera ends the trial, not the experiment."""
    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 14, scene_settings=params.scene("valve")
    )
    place_robot(robot, np.array([0.0, 0, 600, 0, 0, 0]), 750.0)  # through the table
    result = run_trial(robot, pos, ServoConfig(), 750.0)
    assert result.status == "no_start" and result.reason.startswith("no view: valve:"), result.reason
    assert len(result.steps) == 1 and result.steps[0].estimate is None
    np.testing.assert_allclose(result.final_error[:3], [0, 0, 600], atol=0.5)


class _LosesTheObjectAfter:
    """A positioner that measures like ``inner`` for ``images`` images, then loses the object."""

    def __init__(self, inner, images: int) -> None:
        self.inner, self.left = inner, images

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def measure(self, frame):
        from pipeline.errors import DescriptorError

        self.left -= 1
        if self.left < 0:
            raise DescriptorError("points: expected 4 blobs, found 3 (object lost)")
        return self.inner.measure(frame)


def test_losing_the_object_after_a_move_is_divergence(positioner):
    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 12, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([20.0, -10, 5, 1, 0, 0]), 750.0)
    result = run_trial(robot, _LosesTheObjectAfter(pos, 2), ServoConfig(), 750.0)
    assert result.status == "diverged" and "object lost" in result.reason
    assert [s.move for s in result.steps] == [0, 1, 2]


@pytest.mark.parametrize(
    "scene, displacement",
    [
        ("valve", [0.0, 0, 600, 0, 0, 0]),  # the camera under the table
        ("valve", [0.0, 0, 450, 0, 0, 0]),  # the camera inside the valve's hand wheel
        ("cylinder_head", [0.0, 0, 540, 0, 0, 0]),  # ribs behind the camera
    ],
)
def test_scenes_refuse_a_view_they_cannot_render(scene, displacement):
    from pipeline.camera import StereoRig
    from pipeline.errors import NoViewError
    from pipeline.geometry import displacement_to_pose
    from pipeline.scenes import build_scene

    params = parse_params(tiny_params_dict())
    rig = StereoRig.from_config(params.camera)
    pose = displacement_to_pose(np.array(displacement), 550.0) @ rig.camera_in_rig("left")
    with pytest.raises(NoViewError, match=f"^{scene}: "):
        build_scene(params.scene(scene)).render(rig.camera, pose)


def test_move_limit_ends_a_trial(positioner):
    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 13, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([20.0, 10, -10, 1, 1, 1]), 750.0)
    result = run_trial(robot, pos, ServoConfig(stop_rule="max_moves", max_moves=3), 750.0)
    assert result.status == "max_moves" and result.movements == 3


def test_model_files_hold_the_reference(trained_points4):
    meta = json.loads((trained_points4 / "data/models/points4_points.json").read_text())
    assert meta["input_columns"] == [f"left_{c}{i}" for i in range(4) for c in "uv"]
    assert meta["architecture"] == {"hidden": [30], "activation": "tanh", "outputs": 6}
    reg = PoseRegressor.load(trained_points4 / "data/models/points4_points")
    assert reg.reference_images["left"].shape == (128, 128)
    # the reference image's own offsets give an estimate near zero
    est = reg.predict(np.zeros(8))
    assert np.abs(est[:3]).max() < 2.0 and np.abs(est[3:]).max() < 0.2


def test_model_files_hold_their_training_domain(trained_points4):
    """The standardised training inputs travel with the model; their own distance is zero."""
    from pipeline.dataset import network_arrays, read_features
    from pipeline.model import nearest_distances

    reg = PoseRegressor.load(trained_points4 / "data/models/points4_points")
    table = read_features(trained_points4 / "data/features/points4/points.parquet")
    x_train, _, _ = network_arrays(table, reg.input_columns, "train")
    x_test, _, _ = network_arrays(table, reg.input_columns, "test")
    # the domain: the training inputs and the captures about the reference, where trials end
    about = reg.info.domain.reference_captures
    assert about > 0 and reg.domain_inputs.shape == (len(x_train) + about, 8)
    assert reg.info.domain.train_inputs == len(x_train)
    assert reg.input_distance_q99(x_train[3]) == pytest.approx(0.0, abs=1e-5)
    # by construction 99 % of the test inputs are within 1 (the quantile), the reference well within
    ratios = np.array([reg.input_distance_q99(x) for x in x_test])
    assert np.sum(ratios > 1.0 + 1e-6) <= int(np.ceil(0.01 * len(ratios))) and ratios.max() > 0.5
    assert reg.input_distance_q99(np.zeros(8)) < 1.0
    # an image far outside the training range: offsets 10 × the largest seen
    assert reg.input_distance_q99(10 * np.abs(x_train).max(axis=0)) > 5.0
    d = nearest_distances(reg.standardise(x_test[:5]), reg.domain_inputs)
    brute = [min(np.linalg.norm(reg.standardise(x) - p) for p in reg.domain_inputs.astype(float)) for x in x_test[:5]]
    np.testing.assert_allclose(d, brute, rtol=1e-12)


def test_a_trial_settled_off_the_training_data_is_extrapolated(positioner):
    """The same trial, converged with the default limit, is extrapolated when the limit is tiny."""
    params, pos = positioner
    start = np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5])
    results = {}
    for limit in (1.0, 1e-6, None):
        robot = build_robot(
            RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
        )
        place_robot(robot, start, 750.0)
        results[limit] = run_trial(robot, pos, ServoConfig(max_input_distance_q99=limit), 750.0)
    assert results[1.0].status == "converged" and results[None].status == "converged"
    bad = results[1e-6]
    assert bad.status == "extrapolated" and "the network extrapolates" in bad.reason, bad.reason
    np.testing.assert_array_equal(bad.final_error, results[1.0].final_error)  # same moves, other verdict


def test_frames_per_move_averages_the_commands_of_frames_at_one_pose(positioner):
    """frames_per_move: K captures at each pose, the move from the mean of their K commands."""
    params, pos = positioner

    class Spy:  # the real positioner, its commands recorded
        def __init__(self, inner):
            self.inner, self.vectors = inner, []

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def command(self, meas):
            c = self.inner.command(meas)
            self.vectors.append(c.vector)
            return c

    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
    )
    captures = []
    capture = robot.capture
    robot.capture = lambda: captures.append(1) or capture()
    place_robot(robot, np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5]), 750.0)
    spy = Spy(pos)
    result = run_trial(robot, spy, ServoConfig(frames_per_move=3, max_moves=4, stop_rule="max_moves"), 750.0)
    assert len(captures) == 3 * len(result.steps)
    assert len(spy.vectors) == 3 * len(result.steps)
    for i, step in enumerate(result.steps):
        np.testing.assert_allclose(step.estimate, np.mean(spy.vectors[3 * i : 3 * i + 3], axis=0))
    # three frames of one pose differ only by their noise: their commands nearly agree
    first = np.array(spy.vectors[:3])
    assert np.abs(first - first.mean(axis=0)).max() < 0.05 * np.abs(first.mean(axis=0)).max()


def test_a_reference_taken_in_the_scene_replaces_the_model_s(positioner):
    """``reference: scene``: the positioner's reference state and values from captures at the
    reference in the trials' scene, the networks the model's."""
    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 21, scene_settings=params.scene("points4")
    )
    frames = [dict(robot.capture().images) for _ in range(4)]
    seen = pos.with_reference(frames)
    values = np.mean([pos.descriptor.compute(f["left"], seen.reference_states["left"]) for f in frames], axis=0)
    np.testing.assert_allclose(seen.reference_values["left"], values)
    assert seen.regressor is pos.regressor and pos.reference_values is not seen.reference_values
    # at the reference itself its input is the captures' noise about their mean, near zero
    from pipeline.robots import StereoFrame

    assert np.abs(seen.measure(StereoFrame(images=frames[0], stamp_ns=0)).feature_error).max() < 0.5


class _Agrees:
    """A next stage that sees its reference once the rig is within ``radius_mm`` of it."""

    stage = "fine"

    def __init__(self, robot, radius_mm):
        self.robot, self.radius_mm = robot, radius_mm

    def measure(self, frame):
        return np.linalg.norm(place_robot.__globals__["true_displacement"](self.robot, 750.0)[:3])

    def agreement(self, distance_mm):
        return 1.0 if distance_mm < self.radius_mm else 0.1


def test_a_stage_hands_over_once_the_next_one_sees_its_reference(positioner):
    from pipeline.servo.loop import _ready

    params, pos = positioner
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5]), 750.0)
    full = run_trial(robot, pos, ServoConfig(), 750.0)
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5]), 750.0)
    early = run_trial(robot, pos, ServoConfig(), 750.0, ready=_ready(_Agrees(robot, 10.0), 0.5))
    assert early.status == "converged" and early.reason.startswith("handed over: the fine stage sees 100%")
    assert early.movements < full.movements
    assert np.linalg.norm(early.final_error[:3]) < 10.0


class _Extrapolates:
    """The network, but its input always off the training data: it settles ``extrapolated``."""

    def __init__(self, inner) -> None:
        self.inner = inner

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def input_distance_q99(self, measurement):
        return 10.0


def test_hand_over_settled_lets_the_fine_stage_take_over_where_the_coarse_one_extrapolated(positioner):
    """``hand_over: converged`` ends the trial where the coarse stage settled off its data;
    ``settled`` hands over there, and the fine stage's own checks judge the end."""
    from pipeline.camera import StereoRig
    from pipeline.controllers.ibvs import PointIBVS
    from pipeline.scenes import build_scene
    from pipeline.servo.loop import run_stages

    params, pos = positioner
    reference = (
        build_robot(
            RobotSettings(params.robot, params.camera, params.sensor), 0, scene_settings=params.scene("points4")
        )
        .capture()
        .images
    )
    points_mm = build_scene(params.scene("points4")).keypoints_mm()
    ibvs = PointIBVS(reference, StereoRig.from_config(params.camera), points_mm, stage="fine")
    ends = {}
    for hand_over in ("converged", "settled"):
        robot = build_robot(
            RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
        )
        place_robot(robot, np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5]), 750.0)
        configs = [ServoConfig(), ServoConfig(max_moves=10)]
        ends[hand_over] = run_stages(robot, [_Extrapolates(pos), ibvs], configs, 750.0, hand_over=hand_over)
    assert ends["converged"].status == "extrapolated" and {s.stage for s in ends["converged"].steps} == {"coarse"}
    assert ends["settled"].status == "converged" and ends["settled"].steps[-1].stage == "fine"
    assert "coarse stage settled extrapolated" in ends["settled"].reason


class _UnderReads:
    """A positioner that reads its error ``share`` of its size: a weakly seen direction."""

    def __init__(self, inner, share: float) -> None:
        self.inner, self.share = inner, share

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def command(self, measurement):
        from dataclasses import replace

        c = self.inner.command(measurement)
        return replace(c, vector=self.share * np.asarray(c.vector))


def _under_read_end(params, pos, **servo) -> TrialResult:
    """A trial whose rule fires early (a coarse threshold), after which the harmonic schedule
    shrinks the gain, by a law that reads a fifth of its error."""
    cfg = {
        "stop_threshold": 5.0,
        "run_to_max_moves": True,
        "max_moves": 20,
        "settle_schedule": "harmonic",
        "max_input_distance_q99": None,
        "max_spread_q99": None,
    }
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 11, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([30.0, -25.0, 40.0, 2.0, -2.5, 1.5]), 750.0)
    return run_trial(robot, _UnderReads(pos, 0.2), ServoConfig(**cfg, **servo), 750.0)


def test_a_trial_whose_estimates_keep_pointing_one_way_after_it_settled_is_unsettled(positioner):
    """The rule fires early (a coarse threshold), the harmonic schedule then shrinks the gain, and
    a law that reads a fifth of its error is still far off at the move limit: its estimates since
    the rule fired all point one way, so the trial is unsettled, not converged."""
    params, pos = positioner
    ends = {limit: _under_read_end(params, pos, max_drift_t=limit) for limit in (None, 5.0)}
    assert ends[None].status == "converged" and np.abs(ends[None].final_error[:3]).max() > 3.0  # a false claim
    assert ends[5.0].status == "unsettled", ends[5.0].reason
    assert "standard errors from zero" in ends[5.0].reason and ends[5.0].steps[-1].verdict == "unsettled"


def test_a_trial_judged_far_from_its_laws_fixed_point_is_unsettled(positioner):
    """As above: at the move limit its image error is still far above the noise, so the end
    check calls it unsettled."""
    params, pos = positioner
    ends = {limit: _under_read_end(params, pos, max_end_image_error=limit) for limit in (None, 1.0)}
    assert ends[None].status == "converged" and ends[None].steps[-1].measurement.image_error > 1.0
    assert ends[1.0].status == "unsettled" and "not at the law's fixed point" in ends[1.0].reason
