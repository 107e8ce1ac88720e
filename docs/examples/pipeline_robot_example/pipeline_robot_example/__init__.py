"""An example robot backend: the shape of a lab's driver for the pipeline.

A driver implements three methods (``pipeline.robots.Robot``) and ships a factory in the
``pipeline.robots`` entry-point group (see ``pyproject.toml``). Two things are its job:

- **the rig is the tool.** The pipeline moves and reports the stereo rig's frame (midway
  between the cameras, OpenCV axes: x right, y down, z forward). A controller moves its
  flange, so the driver applies the hand-eye transform ``rig_in_tool``;
- **poses are relative to the reference.** The robot is at the reference pose when a stage
  creates the backend; ``pose()`` is the rig's pose relative to that one (or None if the
  robot cannot tell, e.g. an open-loop stage).

A real driver would talk to the vendor's controller and the cameras. So that the example
runs anywhere, its "controller" is :class:`SimulatedController`, the pipeline's simulator
placed somewhere in a robot base frame; replace that class with your SDK calls.

For tracking experiments a driver also offers the velocity interface
(``pipeline.robots.velocity``): the camera's period and the latency, switching velocity
control on and off, and a rig twist each period, which it turns into a flange twist by the
same hand-eye transform; and ``set_target_motion``, which a cell's driver maps to its conveyor
(here the simulated world's).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipeline.geometry import Pose, displacement_to_pose
from pipeline.robots import StereoFrame

# Where the simulated controller's base sees the rig at the reference pose (mm, deg).
BASE_TO_REFERENCE_RIG = displacement_to_pose([400.0, -120.0, 650.0, 180.0, 0.0, 30.0], 0.0)


class SimulatedController:
    """Stands in for a vendor SDK: flange poses in the base frame (mm), and a camera grabber."""

    def __init__(self, params_file: str, scene: str, seed: int, rig_in_tool: Pose) -> None:
        from pipeline.camera import SensorModel, StereoRig
        from pipeline.config import load_params
        from pipeline.robots.sim_velocity import SimVelocityRobot
        from pipeline.scenes import build_scene

        params = load_params(params_file)
        # the simulator with its velocity interface (in position control, the plain simulator)
        self._sim = SimVelocityRobot(
            scene=build_scene(params.scene(scene)),
            rig=StereoRig.from_config(params.camera),
            sensor=SensorModel.from_config(params.sensor),
            repeatability_mm=params.robot.repeatability_mm,
            repeatability_deg=params.robot.repeatability_deg,
            seed=seed,
            velocity=params.velocity_robot,
        )
        self._rig_in_tool = rig_in_tool
        self.connected = True

    def flange_pose(self) -> Pose:
        return BASE_TO_REFERENCE_RIG @ self._sim.pose() @ self._rig_in_tool.inverse()

    def move_flange_to(self, target: Pose) -> None:
        rig_target = BASE_TO_REFERENCE_RIG.inverse() @ target @ self._rig_in_tool
        self._sim.move_relative(self._sim.pose().inverse() @ rig_target)

    def grab(self) -> StereoFrame:
        return self._sim.capture(("left", "right"))

    # -- velocity control (a vendor's "speed" commands, e.g. a UR's speedl) ------------------
    @property
    def camera_period_s(self) -> float:
        return self._sim.frame_period_s

    @property
    def latency_frames(self) -> int:
        return self._sim.latency_frames

    def start_velocity(self) -> None:
        self._sim.start_velocity_control()

    def set_flange_twist(self, twist_mm_deg_s: np.ndarray) -> None:
        """The flange's twist in its own frame (mm/s, deg/s), held until the next."""
        self._sim.set_velocity(_twist_in(self._rig_in_tool.inverse(), twist_mm_deg_s))

    def stop_velocity(self) -> None:
        self._sim.stop_velocity_control()

    def run_conveyor(self, trajectory) -> None:
        """The simulated cell's conveyor: the part at its start, moving from the next start of velocity control."""
        self._sim.set_target_motion(trajectory)

    def disconnect(self) -> None:
        self.connected = False


class ExampleRobot:
    """The driver: the Robot protocol over a controller and a hand-eye calibration."""

    def __init__(self, controller: SimulatedController, rig_in_tool: Pose, report_pose: bool = True) -> None:
        self.controller = controller
        self.rig_in_tool = rig_in_tool
        self.report_pose = report_pose
        self._reference = self._rig_in_base()  # the robot starts at the reference pose

    def _rig_in_base(self) -> Pose:
        return self.controller.flange_pose() @ self.rig_in_tool

    def move_relative(self, motion: Pose) -> None:
        """``T_new = T_current · motion`` of the rig, as a flange target for the controller."""
        target_rig = self._rig_in_base() @ motion
        self.controller.move_flange_to(target_rig @ self.rig_in_tool.inverse())

    def capture(self, cameras: Sequence[str] = ("left", "right")) -> StereoFrame:
        frame = self.controller.grab()
        return StereoFrame({c: frame.images[c] for c in cameras}, frame.stamp_ns)

    def pose(self) -> Pose | None:
        if not self.report_pose:
            return None
        return self._reference.inverse() @ self._rig_in_base()

    def close(self) -> None:
        self.controller.disconnect()

    # -- the velocity interface (tracking experiments) ---------------------------------------
    @property
    def frame_period_s(self) -> float:
        return self.controller.camera_period_s

    @property
    def latency_frames(self) -> int:
        return self.controller.latency_frames

    def start_velocity_control(self) -> None:
        self.controller.start_velocity()

    def set_velocity(self, twist_mm_deg_s: np.ndarray) -> None:
        """The rig's twist (its frame; mm/s, deg/s) as the flange's, by the hand-eye transform."""
        self.controller.set_flange_twist(_twist_in(self.rig_in_tool, twist_mm_deg_s))

    def stop_velocity_control(self) -> None:
        self.controller.stop_velocity()

    def set_target_motion(self, trajectory) -> None:
        """What the cell's conveyor is to do (``trajectory.describe()``: its kind and speed)."""
        self.controller.run_conveyor(trajectory)


def _twist_in(frame_b_in_a: Pose, twist_mm_deg_s: np.ndarray) -> np.ndarray:
    """A body twist of frame b (mm/s, deg/s) as frame a's, for ``frame_b_in_a = T_a_b`` of one rigid
    body: ``ξ_a = Ad(T_a_b) ξ_b`` with ``Ad = [[R, [t]× R], [0, R]]``."""
    from pipeline.controllers.twist import velocity_twist_matrix

    xi = np.asarray(twist_mm_deg_s, dtype=np.float64).copy()
    xi[3:] = np.radians(xi[3:])
    out = velocity_twist_matrix(frame_b_in_a) @ xi
    out[3:] = np.degrees(out[3:])
    return out


def make_robot(
    params: str = "params.yaml",
    scene: str = "points4",
    seed: int = 0,
    report_pose: bool = True,
    rig_in_tool_mm_deg: Sequence[float] = (0.0, 0.0, 80.0, 0.0, 0.0, 90.0),
) -> ExampleRobot:
    """The entry point: ``robot.options`` from params arrive here as keyword arguments.

    ``params``, ``scene`` and ``seed`` set up the simulated controller; ``rig_in_tool_mm_deg``
    is the hand-eye calibration (tx, ty, tz mm; rx, ry, rz deg); ``report_pose: false``
    behaves like a robot that cannot report its pose.
    """
    rig_in_tool = displacement_to_pose(list(rig_in_tool_mm_deg), 0.0)
    controller = SimulatedController(params, scene, int(seed), rig_in_tool)
    return ExampleRobot(controller, rig_in_tool, report_pose=bool(report_pose))
