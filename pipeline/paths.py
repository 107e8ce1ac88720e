"""Where each stage reads and writes (DESIGN.md, "Stage contracts"); relative to the project root."""

from __future__ import annotations

from pathlib import Path


def recording(dataset: str) -> Path:
    return Path("recordings/acquire") / f"{dataset}.mcap"


def features_dir(dataset: str) -> Path:
    return Path("data/features") / dataset


def features(dataset: str, descriptor: str) -> Path:
    return features_dir(dataset) / f"{descriptor}.parquet"


def feature_reference(dataset: str, descriptor: str) -> Path:
    return features_dir(dataset) / f"{descriptor}.reference.json"


def model_prefix(model: str) -> Path:
    return Path("data/models") / model


def train_metrics(model: str) -> Path:
    return Path("data/metrics/train") / f"{model}.json"


def learning_curve(model: str) -> Path:
    return Path("data/plots/train") / f"{model}.csv"


def trials(experiment: str) -> Path:
    return Path("data/trials") / f"{experiment}.parquet"


def evaluate_metrics(experiment: str) -> Path:
    """The experiment's full statistics (DESIGN.md shape): a DVC output, not a DVC metric."""
    return Path("data/metrics/evaluate") / f"{experiment}.json"


def evaluate_summary(experiment: str) -> Path:
    """The few figures ``dvc metrics show`` lists, one file per generalisation ratio."""
    return Path("data/metrics/summary") / experiment


def train_summary(model: str) -> Path:
    return Path("data/metrics/summary") / f"{model}.json"


def trials_rrd(experiment: str) -> Path:
    return Path("recordings/trials") / f"{experiment}.rrd"


def table(name: str) -> Path:
    return Path("data/tables") / f"{name}.md"


def bounds_metrics(name: str) -> Path:
    return Path("data/metrics/bounds") / f"{name}.json"


def domain_metrics(name: str) -> Path:
    return Path("data/metrics/domain") / f"{name}.json"


def tracking_trials(experiment: str) -> Path:
    """A tracking experiment's frames: one row a trial a frame."""
    return Path("data/tracking") / f"{experiment}.parquet"


def tracking_metrics(experiment: str) -> Path:
    return Path("data/metrics/tracking") / f"{experiment}.json"


def tracking_plot(experiment: str) -> Path:
    """The experiment's figure: tracking error and converged fraction against the target's speed."""
    return Path("data/plots/tracking") / f"{experiment}.png"


def tracking_rrd(experiment: str) -> Path:
    return Path("recordings/tracking") / f"{experiment}.rrd"
