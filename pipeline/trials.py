"""Where servo trials start: the same start poses and robot seed for every controller.

For each generalisation ratio, ``trials`` initial displacements uniform within ``ratio ×``
the training ranges (section 2.3: 1, 2 and 3 × in table 1), drawn from the experiment's seed;
a second stream of the same seed seeds the robot (its repeatability and sensor noise).
"""

from __future__ import annotations

import numpy as np

from pipeline.geometry import random_displacements


def ratio_key(ratio: float) -> str:
    """A ratio as it names a metrics entry (``1``, ``2``, ``2.5``)."""
    return f"{ratio:g}"


def start_displacements(seed: int, trials: int, ratios: list[float], translation_mm: float,
                        rotation_deg: float) -> tuple[list[tuple[float, np.ndarray]], int]:
    """``[(ratio, starts (trials, 6))]`` in ratio order, and the robot's seed."""
    pose_seq, robot_seq = np.random.SeedSequence(seed).spawn(2)
    rng = np.random.default_rng(pose_seq)
    starts = [(float(r), random_displacements(rng, trials, r * translation_mm, r * rotation_deg)) for r in ratios]
    return starts, int(robot_seq.generate_state(1)[0])
