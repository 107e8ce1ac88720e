"""The project's own exceptions.

Every error a user can cause (a bad params value, a corrupt recording, an object that leaves
the view) is a ``PipelineError`` whose message names the file, key, topic or sample at fault.
The CLI prints the message and exits with status 2, without a traceback.
"""

from __future__ import annotations


class PipelineError(Exception):
    """Base class: an error caused by input, reported to the user as one clear message."""


class ParamsError(PipelineError):
    """``params.yaml`` is missing, unreadable, or has an unknown key or a bad value."""


class AblationError(PipelineError):
    """``ablations.yaml`` is invalid, or an ablation run (``dvc exp``, ``dvc queue``) failed."""


class RecordingError(PipelineError):
    """An MCAP recording is missing, truncated, corrupt, or lacks a topic or field."""


class DescriptorError(PipelineError):
    """A descriptor cannot be computed from an image (object lost, empty contour, ...)."""


class ControllerError(PipelineError):
    """A visual servoing controller was given inconsistent inputs (image shapes, camera names,
    depth maps, 3-D points) or cannot form its command (a singular interaction matrix)."""


class ModelError(PipelineError):
    """A model file is missing, malformed, or does not match the features it is given."""


class RobotError(PipelineError):
    """A robot backend cannot be loaded or refused a command."""


class BoundsError(PipelineError):
    """A bound cannot be computed: no finite-difference step in the linear regime, images that
    do not change with a parameter, or a servo schedule without a steady state."""


class NoViewError(RobotError):
    """The robot is where no usable image can be taken (the simulator: part of the scene is
    behind the camera; a real backend may raise it for a pose it cannot image). The servo
    ends that trial as diverged and goes on; any other ``RobotError`` stops the stage."""


class OutputError(PipelineError):
    """An output cannot be written (a full disk, a file where a directory should be, …)."""


class TrainingError(PipelineError):
    """A network cannot be trained with its settings: too few samples to fit, or a loss that
    diverged (a learning rate or weight decay too large for the data)."""


class BusyError(PipelineError):
    """Another run of the same stage is writing the same outputs (it holds the stage's lock)."""
