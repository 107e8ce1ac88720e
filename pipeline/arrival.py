"""``arrival``: whether a trial truly reached the reference — the ground truth beside its outcome.

A trial's outcome (``converged``, ``stalled``, …) is the servo's own verdict, judged on the
images; on the simulator the final pose is known, so each trial is also marked ``arrived``
when its true final displacement is within ``translation_mm`` on every translation axis and
``rotation_deg`` on every rotation axis (default 1 mm and 0.2°): a gate's ``converged`` can
then be checked against the truth, and a controller scored on what the robot did, whatever
its gate says. One box for every experiment, so that the fractions compare.
"""

from __future__ import annotations

from typing import cast

import numpy as np
from pydantic import Field

from pipeline.settings import Section


class ArrivalConfig(Section):
    """``arrival``: the box about the reference a trial's true final pose must be in (mm, deg, per axis)."""

    translation_mm: float = Field(1.0, gt=0, le=1000)
    rotation_deg: float = Field(0.2, gt=0, le=180)


def arrived(displacements: np.ndarray, cfg: ArrivalConfig) -> np.ndarray:
    """Per row of ``displacements`` (N, 6) (mm, deg), whether every axis is within the box;
    a non-finite displacement (no ground truth) has not arrived."""
    d = np.atleast_2d(np.asarray(displacements, dtype=np.float64))
    with np.errstate(invalid="ignore"):
        inside = (np.abs(d[:, :3]) <= cfg.translation_mm).all(axis=1) & (np.abs(d[:, 3:]) <= cfg.rotation_deg).all(
            axis=1
        )
    return cast(np.ndarray, inside & np.isfinite(d).all(axis=1))  # all(axis=1) of 2-D: an array
