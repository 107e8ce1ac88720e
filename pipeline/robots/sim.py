"""``sim``: the built-in simulated robot with a wrist-mounted stereo rig.

It is a real backend, not a test double: moves are executed with the robot's repeatability
noise, and captures render the scene through the pinhole rig and the sensor model.

Like a real controller, it *reports* the commanded pose; the executed pose differs by a fresh
repeatability error on every move (errors do not accumulate, since the controller moves to
its commanded target each time). The executed pose is :attr:`SimRobot.true_pose`, the
ground truth that the evaluation scores against.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import cv2
import numpy as np

from pipeline.camera import SensorModel, StereoRig
from pipeline.geometry import Pose
from pipeline.robots.base import StereoFrame
from pipeline.scenes.base import Scene

MOVE_DURATION_NS = 500_000_000  # simulated clock: a move takes 0.5 s
FRAME_PERIOD_NS = 40_000_000  # and a capture 40 ms (the paper's digitiser rate)


class SimRobot:
    """Simulated robot; starts at the reference pose."""

    def __init__(
        self,
        scene: Scene,
        rig: StereoRig,
        sensor: SensorModel,
        repeatability_mm: float,
        repeatability_deg: float,
        seed: int,
        start_ns: int = 0,
    ) -> None:
        self.scene = scene
        self.rig = rig
        self.sensor = sensor
        self.repeatability_mm = repeatability_mm
        self.repeatability_deg = repeatability_deg
        motion_seq, sensor_seq = np.random.SeedSequence(seed).spawn(2)
        self._motion_rng = np.random.default_rng(motion_seq)
        self._sensor_rng = np.random.default_rng(sensor_seq)
        self._commanded = Pose.identity()
        self._true = Pose.identity()
        self._clock_ns = start_ns
        # a perturbed scene (pipeline.perturbations.scene) sets each capture's conditions from
        # the clock and from streams of its own, seeded with this robot's seed
        self._conditions = scene.conditions(seed) if hasattr(scene, "conditions") else None

    # -- Robot protocol ------------------------------------------------------------------

    def move_relative(self, motion: Pose) -> None:
        self._commanded = self._commanded @ motion
        self._true = self._commanded @ self._repeatability_error()
        self._clock_ns += MOVE_DURATION_NS

    def capture(self, cameras: Sequence[str] = ("left", "right")) -> StereoFrame:
        images, keypoints = self._exposed(cameras, self._true)
        self._clock_ns += FRAME_PERIOD_NS
        return StereoFrame(images=images, stamp_ns=self._clock_ns, keypoints_px=keypoints)

    def _exposed(
        self, cameras: Sequence[str], rig_in_scene: Pose
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The images (and exact keypoint projections) of the rig at ``rig_in_scene``, the rig's
        pose in the scene's frame, at the robot's clock: one capture's sensor noise and lighting."""
        lighting = self.sensor.draw_lighting(self._sensor_rng)
        images: dict[str, np.ndarray] = {}
        keypoints: dict[str, np.ndarray] = {}
        pts = self.scene.keypoints_mm()
        conditions = self._conditions.at(self._clock_ns * 1e-9) if self._conditions is not None else None
        for name in cameras:
            cam_pose = rig_in_scene @ self.rig.camera_in_rig(name)
            if conditions is None:
                radiance = self.scene.render(self.rig.camera, cam_pose)
            else:  # a scene that takes lighting conditions (the Scene protocol's render does not)
                lit: Callable[..., np.ndarray] = self.scene.render
                radiance = lit(self.rig.camera, cam_pose, conditions)
            images[name] = self.sensor.expose(radiance, lighting, self._sensor_rng)
            if pts is not None:
                keypoints[name] = self.rig.camera.project(cam_pose.inverse().apply(pts))
        return images, keypoints

    def pose(self) -> Pose:
        return self._commanded

    # -- simulator only ------------------------------------------------------------------

    @property
    def true_pose(self) -> Pose:
        """The executed pose of the rig in the reference frame (ground truth)."""
        return self._true

    def _repeatability_error(self) -> Pose:
        t = self._motion_rng.standard_normal(3) * self.repeatability_mm
        r = self._motion_rng.standard_normal(3) * np.radians(self.repeatability_deg)
        return Pose(cv2.Rodrigues(r)[0], t)  # rotation vector (rad) → matrix
