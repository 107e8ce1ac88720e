"""The simulator's velocity interface against analytic trajectories, and the refusals."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.camera import CameraConfig, SensorConfig, SensorModel, StereoRig
from pipeline.controllers.twist import screw_deg_to_rad, screw_to_move
from pipeline.errors import RobotError
from pipeline.geometry import Pose, displacement_to_pose, pose_to_displacement
from pipeline.robots import RobotConfig
from pipeline.robots.sim import SimRobot
from pipeline.robots.sim_velocity import SimVelocityRobot
from pipeline.robots.velocity import VelocityRobotConfig, velocity_robot
from pipeline.scenes import build_scene
from pipeline.scenes.points4 import Points4Scene
from pipeline.tracking.target import ConveyorTarget, trajectory

SCENE = build_scene(Points4Scene(kind="points4"))
RIG = StereoRig.from_config(CameraConfig())


def make(velocity: VelocityRobotConfig, repeatability: float = 0.0, seed: int = 3) -> SimVelocityRobot:
    return SimVelocityRobot(
        scene=SCENE,
        rig=RIG,
        sensor=SensorModel.from_config(SensorConfig()),
        repeatability_mm=repeatability,
        repeatability_deg=repeatability,
        seed=seed,
        velocity=velocity,
    )


def ramp_pose(t_s: float, start_s: float, rate_per_s: float, twist_mm_rad: np.ndarray) -> Pose:
    """A twist reached from rest at a constant rate along its own screw: ``exp(S(t) ξ)`` with
    ``S = ∫ min(1, rate (t − start))``."""
    u = max(t_s - start_s, 0.0)
    ramp = 1.0 / rate_per_s
    s = 0.5 * rate_per_s * u * u if u <= ramp else 0.5 * ramp + (u - ramp)
    return screw_to_move(s * twist_mm_rad)


@pytest.mark.parametrize("latency", [0, 2])
def test_a_twist_from_rest_follows_the_analytic_ramp_and_screw(latency):
    cfg = VelocityRobotConfig(
        rate_hz=25.0, latency_frames=latency, max_accel_mm_s2=400.0, max_accel_deg_s2=1e6, substeps=3
    )
    robot = make(cfg)
    twist = np.array([40.0, -20.0, 10.0, 3.0, -2.0, 5.0])  # mm/s, deg/s: well within the speed limits
    xi = screw_deg_to_rad(twist)
    rate = cfg.max_accel_mm_s2 / np.linalg.norm(twist[:3])  # the translation's limit binds
    period = 1.0 / cfg.rate_hz
    robot.start_velocity_control()
    robot.capture()  # frame 0, t = 0
    robot.set_velocity(twist)  # after frame 0: in effect from frame `latency`
    for k in range(1, 40):
        robot.capture()
        expected = ramp_pose(k * period, latency * period, rate, xi)
        assert np.allclose(robot.pose().as_matrix(), expected.as_matrix(), atol=1e-9), k
        assert robot.true_pose is not None and np.allclose(robot.true_pose.as_matrix(), expected.as_matrix())


def test_the_speed_limits_scale_the_whole_twist():
    cfg = VelocityRobotConfig(
        latency_frames=0, max_speed_mm_s=50.0, max_speed_deg_s=90.0, max_accel_mm_s2=1e9, max_accel_deg_s2=1e9
    )
    robot = make(cfg)
    robot.start_velocity_control()
    robot.capture()
    robot.set_velocity(np.array([300.0, 0.0, 400.0, 0.0, 20.0, 0.0]))  # 500 mm/s: ten times the limit
    robot.capture()
    moved = pose_to_displacement(robot.pose(), 0.0)
    period = 1.0 / cfg.rate_hz
    expected = screw_to_move(screw_deg_to_rad([30.0, 0.0, 40.0, 0.0, 2.0, 0.0]) * period)  # the same screw, a tenth
    assert np.allclose(robot.pose().as_matrix(), expected.as_matrix(), atol=1e-9), moved


def test_a_brake_ends_at_rest_and_position_control_is_the_plain_simulators():
    cfg = VelocityRobotConfig(latency_frames=1)
    robot = make(cfg, repeatability=0.02)
    plain = SimRobot(
        scene=SCENE,
        rig=RIG,
        sensor=SensorModel.from_config(SensorConfig()),
        repeatability_mm=0.02,
        repeatability_deg=0.02,
        seed=3,
    )
    move = displacement_to_pose([3.0, -2.0, 5.0, 0.5, 0.2, -0.4], 750.0)
    for r in (robot, plain):
        r.move_relative(move)
    a, b = robot.capture(), plain.capture()
    assert a.stamp_ns == b.stamp_ns and all(np.array_equal(a.images[c], b.images[c]) for c in a.images)
    assert np.array_equal(robot.true_pose.as_matrix(), plain.true_pose.as_matrix())
    robot.start_velocity_control()
    robot.capture()
    robot.set_velocity(np.array([100.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    for _ in range(5):
        robot.capture()
    with pytest.raises(RobotError, match="during velocity control"):
        robot.move_relative(move)
    robot.stop_velocity_control()
    at_rest = robot.pose()
    robot.capture()
    assert np.array_equal(robot.pose().as_matrix(), at_rest.as_matrix())
    robot.move_relative(move)  # position control again


def test_the_object_moves_along_its_path_and_a_rig_moving_with_it_sees_the_same_image():
    cfg = VelocityRobotConfig(latency_frames=0, max_accel_mm_s2=1e12, max_accel_deg_s2=1e12, substeps=1)
    robot = make(cfg)
    path = trajectory(ConveyorTarget(kind="conveyor", seed=1, heading_spread_deg=30.0), 50.0, 0, 750.0, 2.0)
    robot.set_target_motion(path)
    robot.start_velocity_control()
    first = robot.capture()
    heading = path.displacement_at(1.0)[:3] / 50.0  # unit, in the table plane
    robot.set_velocity(np.concatenate([50.0 * heading, np.zeros(3)]))  # the rig frame is W's at rest
    period = 1.0 / cfg.rate_hz
    for k in range(1, 25):
        frame = robot.capture()
        target = path.pose_at(k * period)
        assert np.allclose(robot.true_target_pose.as_matrix(), target.as_matrix())
        assert np.allclose(frame.keypoints_px["left"], first.keypoints_px["left"], atol=1e-9)  # relative pose unchanged
    assert np.allclose(robot.pose().translation_mm, target.translation_mm, atol=1e-9)


class NoVelocity:
    """A look-and-move driver (the test double is the robot driver)."""

    def move_relative(self, motion):
        pass

    def capture(self, cameras=("left", "right")):
        raise AssertionError("not called")

    def pose(self):
        return Pose.identity()


def test_a_backend_without_the_velocity_interface_is_refused_in_one_line(monkeypatch):
    import pipeline.robots.backends as backends

    monkeypatch.setattr(backends, "load_robot", lambda name, **kw: NoVelocity())
    with pytest.raises(RobotError) as err:
        velocity_robot(
            RobotConfig(backend="lab"),
            CameraConfig(),
            SensorConfig(),
            VelocityRobotConfig(),
            None,
            0,
            "tracking_experiments.x",
        )
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(
        "robot backend 'lab' has no velocity interface (lacks start_velocity_control, set_velocity"
    )
    assert "tracking_experiments.x" in message


def test_the_checked_robot_refuses_a_twist_that_is_not_six_finite_numbers():
    robot = velocity_robot(RobotConfig(), CameraConfig(), SensorConfig(), VelocityRobotConfig(), SCENE, 0)
    robot.start_velocity_control()
    robot.capture()
    for bad in (np.zeros(5), np.array([0, 0, np.nan, 0, 0, 0])):
        with pytest.raises(RobotError, match="set_velocity takes 6 finite numbers"):
            robot.set_velocity(bad)
