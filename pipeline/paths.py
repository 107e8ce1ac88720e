"""Where each stage reads and writes (DESIGN.md, "Stage contracts"); relative to the project root.

Every name that goes into a path here must be a :data:`pipeline.settings.Name` (no separator,
no dot): params refuses other keys, and each function refuses them again, so that no name can
lead a stage to write outside the project (``datasets: {../../x: …}``).
"""

from __future__ import annotations

from pathlib import Path

from pipeline.errors import ParamsError
from pipeline.settings import NAME_PATTERN, is_name


def _named(name: str) -> str:
    if not is_name(name):
        raise ParamsError(f"{name!r} is not a name ({NAME_PATTERN}): it would be part of a file path")
    return name


def recording(dataset: str) -> Path:
    return Path("recordings/acquire") / f"{_named(dataset)}.mcap"


def features_dir(dataset: str) -> Path:
    return Path("data/features") / _named(dataset)


def features(dataset: str, descriptor: str) -> Path:
    return features_dir(dataset) / f"{_named(descriptor)}.parquet"


def feature_reference(dataset: str, descriptor: str) -> Path:
    return features_dir(dataset) / f"{_named(descriptor)}.reference.json"


def model_prefix(model: str) -> Path:
    return Path("data/models") / _named(model)


def train_metrics(model: str) -> Path:
    return Path("data/metrics/train") / f"{_named(model)}.json"


def learning_curve(model: str) -> Path:
    return Path("data/plots/train") / f"{_named(model)}.csv"


def trials(experiment: str) -> Path:
    return Path("data/trials") / f"{_named(experiment)}.parquet"


def evaluate_metrics(experiment: str) -> Path:
    """The experiment's full statistics (DESIGN.md shape): a DVC output, not a DVC metric."""
    return Path("data/metrics/evaluate") / f"{_named(experiment)}.json"


def evaluate_summary(experiment: str) -> Path:
    """The few figures ``dvc metrics show`` lists, one file per generalisation ratio."""
    return Path("data/metrics/summary") / _named(experiment)


def train_summary(model: str) -> Path:
    return Path("data/metrics/summary") / f"{_named(model)}.json"


def trials_rrd(experiment: str) -> Path:
    return Path("recordings/trials") / f"{_named(experiment)}.rrd"


def table(name: str) -> Path:
    return Path("data/tables") / f"{_named(name)}.md"


def bounds_metrics(name: str) -> Path:
    return Path("data/metrics/bounds") / f"{_named(name)}.json"


def domain_metrics(name: str) -> Path:
    return Path("data/metrics/domain") / f"{_named(name)}.json"


def tracking_trials(experiment: str) -> Path:
    """A tracking experiment's frames: one row a trial a frame."""
    return Path("data/tracking") / f"{_named(experiment)}.parquet"


def tracking_metrics(experiment: str) -> Path:
    return Path("data/metrics/tracking") / f"{_named(experiment)}.json"


def tracking_plot(experiment: str) -> Path:
    """The experiment's figure: tracking error and converged fraction against the target's speed."""
    return Path("data/plots/tracking") / f"{_named(experiment)}.png"


def tracking_rrd(experiment: str) -> Path:
    return Path("recordings/tracking") / f"{_named(experiment)}.rrd"
