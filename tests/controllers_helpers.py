"""Shared helpers of the controller tests: a noise-free simulated rig on the points4 scene."""

from __future__ import annotations

import numpy as np

from pipeline.camera import PinholeCamera, SensorModel, StereoRig
from pipeline.geometry import pose_to_displacement
from pipeline.robots.sim import SimRobot
from pipeline.scenes.points4 import Points4, Points4Scene
from pipeline.servo.loop import place_robot

CENTER_MM = 750.0


def points4_scene() -> Points4:
    return Points4.from_config(
        Points4Scene(
            kind="points4",
            distance_mm=750.0,
            side_mm=100.0,
            depth_offset_mm=100.0,
            planar=False,
            dot_radius_mm=10.0,
            background_grey=30.0,
            dot_grey=220.0,
        )
    )


def rig(baseline_mm: float = 100.0) -> StereoRig:
    return StereoRig(PinholeCamera(128, 128, 150.0, 150.0, 63.5, 63.5), baseline_mm)


def noise_free_robot(scene, the_rig: StereoRig) -> SimRobot:
    """A simulated robot with an ideal sensor and exact moves, at the reference pose."""
    return SimRobot(scene, the_rig, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0)


def truth(robot: SimRobot) -> np.ndarray:
    return pose_to_displacement(robot.true_pose, CENTER_MM)


def place(robot: SimRobot, displacement) -> None:
    place_robot(robot, np.asarray(displacement, dtype=np.float64), CENTER_MM)


def servo(robot: SimRobot, controller, moves: int, gain: float = 1.0) -> list[np.ndarray]:
    """Run ``moves`` look-and-move steps; the true displacement before each and after the last."""
    seen = [truth(robot)]
    for _ in range(moves):
        command = controller.command(controller.measure(robot.capture()))
        robot.move_relative(command.move(gain, CENTER_MM))
        seen.append(truth(robot))
    return seen


__all__ = ["CENTER_MM", "noise_free_robot", "place", "points4_scene", "rig", "servo", "truth"]
