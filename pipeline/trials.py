"""Where servo trials start: the same start poses and robot seed for every controller.

For each generalisation ratio, ``trials`` initial displacements uniform within ``ratio ×``
the training ranges (section 2.3: 1, 2 and 3 × in table 1), drawn from the experiment's seed;
a second stream of the same seed seeds each trial's robot (its repeatability and sensor noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.geometry import random_displacements


def ratio_key(ratio: float) -> str:
    """A ratio as it names a metrics entry (``1``, ``2``, ``2.5``)."""
    return f"{ratio:g}"


@dataclass(frozen=True)
class TrialStart:
    """One trial: where it starts (mm, deg) and the seed of its robot (repeatability, sensor noise)."""

    index: int  # position in the experiment, ratio-major: the order of the trials table
    ratio: float
    trial: int  # index within its ratio
    displacement: np.ndarray
    robot_seed: int


def trial_starts(
    seed: int, trials: int, ratios: list[float], translation_mm: float, rotation_deg: float
) -> list[TrialStart]:
    """Every trial of an experiment, ratio by ratio.

    Each trial has a robot seed of its own, so that a trial's outcome does not depend on the
    trials run before it (nor on which worker process runs it).
    """
    pose_seq, robot_seq = np.random.SeedSequence(seed).spawn(2)
    rng = np.random.default_rng(pose_seq)
    robot_seeds = robot_seq.generate_state(trials * len(ratios))
    out = []
    for i, r in enumerate(ratios):
        for t, d in enumerate(random_displacements(rng, trials, r * translation_mm, r * rotation_deg)):
            k = i * trials + t
            out.append(TrialStart(k, float(r), t, d, int(robot_seeds[k])))
    return out
