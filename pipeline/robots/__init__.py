"""The Robot protocol and the ``robot`` params section; :mod:`.backends` loads a backend by name.

acquire and evaluate talk to a robot only through :class:`Robot`: a relative cartesian move
of the tool, the capture of a stereo pair with its timestamp, and the tool pose if the robot
knows it. ``sim`` (:mod:`pipeline.robots.sim`) is the built-in backend; other backends are
separate packages that register a factory in the ``pipeline.robots`` entry-point group
(``robot.backend: <name>`` in params; the factory is called with ``robot.options``). The
README's "Using a real robot" and ``docs/examples/pipeline_robot_example`` show one.

The *tool* is the stereo rig: its frame is midway between the cameras with OpenCV axes
(x right, y down, z forward); a driver whose controller moves a flange applies its hand-eye
transform itself. A stage creates the robot once, with the robot at the reference pose.

Optional, beyond the protocol: ``true_pose`` (ground truth, the executed pose, which only a
simulator knows; evaluate scores against it, else against ``pose()``) and ``close()``
(called when the stage ends, to release the hardware).
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from pipeline.robots.base import Robot, StereoFrame
from pipeline.settings import Section

__all__ = ["ENTRY_POINT_GROUP", "Robot", "RobotConfig", "StereoFrame"]

ENTRY_POINT_GROUP = "pipeline.robots"


class RobotConfig(Section):
    """``robot``: the backend, and for the simulator its repeatability noise on every move."""

    backend: str = Field("sim", min_length=1)
    options: dict[str, Any] = Field(default_factory=dict)
    repeatability_mm: float = Field(0.02, ge=0, le=10)
    repeatability_deg: float = Field(0.005, ge=0, le=5)
