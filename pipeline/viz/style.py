"""How the Rerun views look: one colour per axis in every plot, the overlay colours, and the
outcome's log level. Kept in one place so every view and the README figures agree."""

from __future__ import annotations

from typing import Literal

from pipeline.servo import outcome

# x red, y green, z blue, as the 3-D view draws its axes; rotation about an axis takes the
# axis's colour (translation and rotation are never in the same plot).
AXIS_COLORS: dict[str, tuple[int, int, int]] = {
    "tx": (235, 87, 87),
    "ty": (72, 190, 96),
    "tz": (86, 146, 255),
    "rx": (235, 87, 87),
    "ry": (72, 190, 96),
    "rz": (86, 146, 255),
}
TRANSLATION_AXES = ("tx", "ty", "tz")
ROTATION_AXES = ("rx", "ry", "rz")

REFERENCE_COLOR = (255, 64, 64)  # marks of the reference image: red X
CURRENT_COLOR = (64, 255, 64)  # marks of the current image: green +
TRAJECTORY_COLOR = (255, 200, 0)
REFERENCE_POSE_COLOR = (255, 64, 64)
SCENE_COLOR = (255, 255, 255)

# A stage's points in the plots: its marker tells the stages of a two-stage trial apart.
StageMarker = Literal["Circle", "Diamond"]  # rerun marker shapes
STAGE_MARKERS: dict[str, StageMarker] = {"coarse": "Circle", "fine": "Diamond"}

# The TextLog level of a trial's last line: the viewer colours WARN yellow and ERROR red.
OUTCOME_LEVEL = {
    outcome.CONVERGED: "INFO",
    outcome.EXTRAPOLATED: "WARN",
    outcome.UNCERTAIN: "WARN",
    outcome.STALLED: "WARN",
    outcome.CHANGED: "WARN",
    outcome.ALIASED: "WARN",
    outcome.UNSETTLED: "WARN",
    outcome.MAX_MOVES: "WARN",
    outcome.DIVERGED: "ERROR",
    outcome.NO_START: "ERROR",
}
HANDOVER_LEVEL = "WARN"

IMAGE_ERROR_UNITS = {"image_error_px": "px", "image_error_rms_grey": "grey levels, RMS"}
# A trial's outcome in its name in the viewer's list of recordings: marks the viewer's fonts
# draw (pipeline/viz/glyphs.py), one a kind of ending.
OUTCOME_MARKS = {
    outcome.CONVERGED: "✓",
    outcome.EXTRAPOLATED: "≈",
    outcome.UNCERTAIN: "?",
    outcome.STALLED: "~",
    outcome.CHANGED: "!",
    outcome.ALIASED: "≠",
    outcome.UNSETTLED: "→",
    outcome.MAX_MOVES: "…",
    outcome.DIVERGED: "✗",
    outcome.NO_START: "∅",
}
