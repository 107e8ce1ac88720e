"""``params.yaml``, typed: :class:`Params` holds the sections and checks that they refer to
each other correctly.

Every knob of the pipeline lives in ``params.yaml``. A section is defined beside the code it
configures (``camera``/``sensor`` in :mod:`pipeline.camera`, ``robot`` in :mod:`pipeline.robots`,
``scenes.<name>`` in its scene module, ``descriptors.<key>`` in its descriptor module,
``models.<name>`` in :mod:`pipeline.model`, ``analytic_models.<name>`` in its controller's
module, ``perturbations.<name>`` in :mod:`pipeline.perturbations`, ``servo`` in
:mod:`pipeline.servo.settings`); datasets, imports, experiments, bounds and convergence domains
are here. Every section is read strictly (:class:`pipeline.settings.Section`): an unknown key,
a wrong type, a non-finite number or an out-of-range value raises
:class:`~pipeline.errors.ParamsError` with a message that names the file and the dotted key
(``models.points4_points.hidden.0``).

The sections defined here are checked when the file is read; a section defined beside its
code is checked when a stage first reads it (``params.scene("valve")``,
``params.models["points4_points"]``), which imports its module then. So a stage imports the
scene, descriptor and controller modules it uses and no other, and dvc.yaml's code deps are
what the stage runs. :func:`load_params` checks every section at once (``complete=False``:
each when first read, as the stages do).

The file itself is read with the YAML parser DVC uses (ruamel.yaml, YAML 1.2), refusing
duplicate keys, so DVC and the pipeline always read the same values.

The top-level ``servo`` section holds the defaults of every experiment's ``servo`` (and a
two-stage experiment's ``fine_servo``); an experiment's own ``servo`` overrides single keys.

Units are in the key names: ``_mm`` millimetres, ``_deg`` degrees, ``_px`` pixels,
``_grey`` 8-bit grey levels.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Generic, Literal, TypeVar

from pydantic import Field, ValidationError, model_validator

from pipeline.controllers import CONTROLLERS, PEERS
from pipeline.descriptors import DESCRIPTOR_NAMES, build_descriptor, descriptor_for_key, settings_key, settings_keys
from pipeline.descriptors import settings_class as descriptor_settings_class
from pipeline.errors import ParamsError
from pipeline.files import check_tree
from pipeline.scenes import SCENES, defect_kinds, lit
from pipeline.scenes import settings_class as scene_settings_class
from pipeline.servo.settings import ServoConfig
from pipeline.settings import MAX_SEED, NAME_PATTERN, Name, Section

if TYPE_CHECKING:
    from pipeline.arrival import ArrivalConfig
    from pipeline.camera import CameraConfig, SensorConfig
    from pipeline.descriptors.base import Descriptor
    from pipeline.model import NeuralModelConfig
    from pipeline.perturbations import PerturbationConfig
    from pipeline.perturbations.augment import AugmentationConfig
    from pipeline.robots import RobotConfig
    from pipeline.robots.velocity import VelocityRobotConfig
    from pipeline.tracking.settings import TrackingConfig, TrackingExperimentConfig

DEFAULT_PARAMS = Path("params.yaml")
UNPERTURBED = "unperturbed"  # the perturbations entry of nothing perturbed, there even if params leave it out
NO_AUGMENTATION = "none"  # the augmentations entry of no sample drawn apart, there even if params leave it out

CameraName = Literal["left", "right"]
T = TypeVar("T")

MIN_FIT_SAMPLES = 2  # training samples a network is fitted on, at least (pipeline/training.py)
MAX_RIG_OFFSET_MM = 5000.0  # imports.<name>.rig_in_tool.translation_mm, per axis


# --------------------------------------------------------------------------- data


class DatasetConfig(Section):
    """One acquisition: a scene, a pose range and sample counts (``acquire@<dataset>``)."""

    scene: str
    seed: int = Field(ge=0, le=MAX_SEED)
    train: int = Field(ge=1, le=1_000_000)
    test: int = Field(ge=1, le=1_000_000)
    translation_mm: float = Field(gt=0, le=1000)
    rotation_deg: float = Field(gt=0, le=45)
    rotation_center_mm: float = Field(ge=0, le=10_000)
    descriptors: list[str] = Field(min_length=1, max_length=64)
    # Further captures about the reference after the reference image (split reference_repeat),
    # in mirrored pairs of small known moves (d, −d), d uniform within ±reference_jitter_*:
    # featurize averages their descriptors into the reference, and train stores the network's
    # mean error over them, which the servo subtracts (servo.subtract_reference_estimate) so that
    # it settles at the reference, not where the network's fit error happens to be zero.
    # The jitter matters: a network's error at one exact pose is not its error where trials
    # end, a small neighbourhood of the reference. 0 repeats: the paper's one reference image.
    reference_repeats: int = Field(0, ge=0, le=10_000)
    reference_jitter_mm: float = Field(0.0, ge=0, le=100)
    reference_jitter_deg: float = Field(0.0, ge=0, le=10)
    perturbation: str = Field(UNPERTURBED, min_length=1)  # perturbations.<name> the samples are acquired under
    # augmentations.<name>: each train and test sample under a perturbation drawn for it
    # (pipeline/perturbations/augment.py); the reference and its captures stay under `perturbation`
    augment: str = Field(NO_AUGMENTATION, min_length=1)


class ImportTopics(Section):
    """Topic names of a foreign recording: images per camera and the tool pose."""

    left: str = Field(min_length=1)
    right: str | None = Field(None, min_length=1)  # None: a mono recording
    pose: str = Field(min_length=1)


class ReferenceSelector(Section):
    """Which stereo pair is the reference: its ``index`` (in stamp order, after pairing), or
    the pair nearest the stamp of the one message on ``topic`` (a marker published when the
    robot was at the reference pose)."""

    index: int | None = Field(None, ge=0, le=100_000_000)
    topic: str | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _exactly_one(self) -> ReferenceSelector:
        if (self.index is None) == (self.topic is None):
            raise ValueError("give exactly one of index or topic")
        return self


class RigInTool(Section):
    """The rig frame (OpenCV axes, midway between the cameras) in the frame the pose topic
    reports, as ``Trans(translation_mm) · R(rotation_deg)`` with the displacement's Euler order."""

    # A hand-eye transform within physical bounds: the rig is mounted within MAX_RIG_OFFSET_MM of
    # the tool frame (a value beyond is a unit mistake, metres for millimetres, or garbage).
    translation_mm: list[Annotated[float, Field(ge=-MAX_RIG_OFFSET_MM, le=MAX_RIG_OFFSET_MM)]] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3
    )
    rotation_deg: list[Annotated[float, Field(ge=-360, le=360)]] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3
    )


class ImportConfig(Section):
    """A recording made elsewhere, e.g. by ``ros2 bag record -s mcap`` (``import@<name>``).

    ``python -m pipeline acquire <name>`` converts it into the project's recording format,
    ``recordings/acquire/<name>.mcap``; featurize and train then treat it like an acquisition.
    """

    path: str = Field(min_length=1)  # an .mcap file, or a rosbag2 directory (metadata.yaml)
    topics: ImportTopics
    pose_type: Literal["auto", "PoseStamped", "TransformStamped"] = "auto"
    stamp: Literal["header", "log_time"] = "header"  # which time pairs the messages
    reference: ReferenceSelector = ReferenceSelector(index=0)
    pair_tolerance_ms: float = Field(5.0, ge=0, le=10_000)
    unpaired: Literal["error", "drop"] = "error"  # an image without a partner or a pose
    mono16_full_scale: int = Field(65535, ge=1, le=65535)  # mono16 value that maps to 255
    rig_in_tool: RigInTool = RigInTool()
    rotation_center_mm: float = Field(ge=0, le=10_000)
    test_fraction: float = Field(0.2, gt=0, lt=1)
    seed: int = Field(0, ge=0, le=MAX_SEED)  # of the random train/test split
    scene: str | None = None  # what the camera looked at, if it is also a simulated scene
    descriptors: list[str] = Field(min_length=1, max_length=64)


# --------------------------------------------------------------------------- servo trials


class ExperimentConfig(Section):
    """Servo trials of one model in one scene (``evaluate@<experiment>``)."""

    model: str
    scene: str
    paper_table: Literal["table1", "table2", "table3", "table4"] | None = None
    ratios: list[Annotated[float, Field(gt=0, le=20)]] = Field(
        default_factory=lambda: [1.0], min_length=1, max_length=100
    )
    trials: int = Field(100, ge=1, le=100_000)
    seed: int = Field(0, ge=0, le=MAX_SEED)
    perturbation: str = Field(UNPERTURBED, min_length=1)  # perturbations.<name> the trials run under
    # model: the positioners' references are their models' (the dataset's reference frame);
    # scene: taken again before the trials, from captures at the reference pose in the trials'
    # scene (perturbation and all: clutter that is already there when the reference is taken)
    reference: Literal["model", "scene"] = "model"
    servo: ServoConfig = ServoConfig()  # the top-level servo section, with this experiment's overrides


class TwoStageExperimentConfig(ExperimentConfig):
    """Section 5: the coarse network (``model``) until its moves settle, then the fine one.

    ``evaluate_two_stage@<experiment>``. The trials start within ``ratios`` × the coarse
    model's ranges; the coarse stage follows ``servo`` (it hands over when its stopping rule
    fires, or at its ``max_moves``), the fine stage ``fine_servo``.
    """

    fine_model: str
    fine_servo: ServoConfig = ServoConfig()
    # converged: the fine stage takes over only where the coarse one converged (or reached its
    # max_moves); settled: also where its rule fired but its checks failed (extrapolated,
    # uncertain, changed), the fine law's own checks judging the end
    hand_over: Literal["converged", "settled"] = "converged"
    # the coarse stage also hands over at the first image where the fine stage sees this share of
    # its reference features agree (a windows law's; null: only when the coarse stage settles)
    hand_over_agreement: float | None = Field(None, gt=0, le=1)

    @model_validator(mode="after")
    def _coarse_hands_over(self) -> TwoStageExperimentConfig:
        if self.servo.run_to_max_moves:
            raise ValueError("servo.run_to_max_moves: the coarse stage hands over when it settles; set it false")
        return self


# --------------------------------------------------------------------------- bounds


class FiniteDifferenceSteps(Section):
    """Finite-difference step of each displacement axis (mm for tx–tz, degrees for rx–rz)."""

    tx: float = Field(gt=0, le=100)
    ty: float = Field(gt=0, le=100)
    tz: float = Field(gt=0, le=100)
    rx: float = Field(gt=0, le=20)
    ry: float = Field(gt=0, le=20)
    rz: float = Field(gt=0, le=20)


class BoundConfig(Section):
    """What the images and the robot allow in one scene (``bounds.<name>``, the bounds stage, pipeline/bounds.py).

    ``dataset``: its ``rotation_center_mm`` parametrises the pose; ``experiment`` (an
    ``experiments`` entry): its servo gains set the robot's floor; ``steps``: the
    finite-difference steps, accepted when halving them changes the bound by at most
    ``linearity_tolerance`` (relative).
    """

    scene: str
    dataset: str
    experiment: str
    steps: FiniteDifferenceSteps
    linearity_tolerance: float = Field(0.25, gt=0, lt=1)


# --------------------------------------------------------------------------- convergence domains


class ConvergenceDomainConfig(Section):
    """Converged fraction against the start offset, per controller (``convergence_domains.<name>``, the domain stage).

    Each of ``experiments`` (single- or two-stage, all of one scene and pose ranges) is run
    again with ``trials`` start poses at each of ``ratios`` × the training ranges, from the
    same ``seed``: the same start poses for every controller, its own servo settings, but its
    last stage's ``max_moves`` the largest of ``budgets``; the figures are given at each
    budget (every trial stopped after at most that many moves, as the loop would have) and at
    convergence (stopped where its rule first fired, within the largest budget). ``best``:
    the entry's candidate for the best positioner of its scene (or null), which the report
    holds against every single-law analytic peer of the entry.
    """

    experiments: list[str] = Field(min_length=1, max_length=100)
    ratios: list[Annotated[float, Field(gt=0, le=20)]] = Field(min_length=1, max_length=100)
    trials: int = Field(40, ge=1, le=100_000)
    seed: int = Field(0, ge=0, le=MAX_SEED)
    budgets: list[Annotated[int, Field(ge=1, le=10_000)]] = Field(
        default_factory=lambda: [10, 20, 30], min_length=1, max_length=100
    )
    best: Name | None = None


# --------------------------------------------------------------------------- the file


Raw = dict[str, Any]  # a section checked when first read: here only a mapping


class ParamsFile(Section):
    """What :func:`parse_params` checks on load: the sections defined here, the shape of the
    others (mappings; a scene's ``kind``, a peer's ``controller``, the descriptors' keys) and
    the names the sections refer to each other by."""

    camera: Raw = Field(default_factory=dict)
    sensor: Raw = Field(default_factory=dict)
    robot: Raw = Field(default_factory=dict)
    servo: ServoConfig = ServoConfig()  # every experiment's defaults
    arrival: Raw = Field(default_factory=dict)  # the box a trial's true final pose must be in: arrived
    scenes: dict[Name, Raw]
    datasets: dict[Name, DatasetConfig]
    imports: dict[Name, ImportConfig] = Field(default_factory=dict)
    descriptors: Raw = Field(default_factory=dict)
    # the simulator's perturbations (pipeline/perturbations): a dataset's or an experiment's own, by name
    perturbations: dict[Name, Raw] = Field(default_factory=dict)
    # randomised perturbations of a dataset's samples, one draw a sample (datasets.<d>.augment)
    augmentations: dict[Name, Raw] = Field(default_factory=dict)
    models: dict[Name, Raw]
    # the analytic peers (ibvs, pbvs, photometric): no learning, built from a dataset's reference
    # frame by a stage of their own, build, since they have no learning curve
    analytic_models: dict[Name, Raw] = Field(default_factory=dict)
    experiments: dict[Name, ExperimentConfig] = Field(default_factory=dict)
    two_stage_experiments: dict[Name, TwoStageExperimentConfig] = Field(default_factory=dict)
    bounds: dict[Name, BoundConfig] = Field(default_factory=dict)
    convergence_domains: dict[Name, ConvergenceDomainConfig] = Field(default_factory=dict)
    # dynamic tracking (pipeline/tracking, docs/tracking.md): the simulator's velocity interface,
    # how the object moves, the continuous loop's defaults and the experiments; each checked
    # when the track stage first reads it
    velocity_robot: Raw = Field(default_factory=dict)
    targets: dict[Name, Raw] = Field(default_factory=dict)
    tracking: Raw = Field(default_factory=dict)  # every tracking experiment's defaults
    tracking_experiments: dict[Name, Raw] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _unperturbed(cls, data: Any) -> Any:
        """``perturbations.unperturbed`` (nothing perturbed) exists even where a params file leaves it out;
        the project's params.yaml writes it, since DVC reads ``perturbations.<name>`` from the file."""
        if not isinstance(data, dict) or not isinstance(data.get("perturbations", {}), dict):
            return data
        table = data.get("perturbations", {})
        if UNPERTURBED in table:
            return data
        return {
            **data,
            "perturbations": {UNPERTURBED: dict.fromkeys(("occluder", "defects", "lighting", "start")), **table},
        }

    @model_validator(mode="before")
    @classmethod
    def _no_augmentation(cls, data: Any) -> Any:
        """``augmentations.none`` (no sample drawn apart) exists even where a params file leaves it out."""
        if not isinstance(data, dict) or not isinstance(data.get("augmentations", {}), dict):
            return data
        table = data.get("augmentations", {})
        if NO_AUGMENTATION in table:
            return data
        empty = {"seed": 0, **dict.fromkeys(("occluder", "defects", "lighting", "start"))}
        return {**data, "augmentations": {NO_AUGMENTATION: empty, **table}}

    @model_validator(mode="before")
    @classmethod
    def _servo_defaults(cls, data: Any) -> Any:
        """Every experiment's servo (and fine_servo) starts from the top-level servo section."""
        if not isinstance(data, dict) or not isinstance(data.get("servo", {}), dict):
            return data
        base = data.get("servo", {})
        out = dict(data)
        for section in ("experiments", "two_stage_experiments"):
            table = data.get(section)
            if not isinstance(table, dict):
                continue
            merged = {}
            for name, e in table.items():
                if isinstance(e, dict):
                    e = dict(e)
                    for key in ("servo", "fine_servo") if section == "two_stage_experiments" else ("servo",):
                        own = e.get(key, {})
                        e[key] = {**base, **own} if isinstance(own, dict) else own
                merged[name] = e
            out[section] = merged
        return out

    @model_validator(mode="after")
    def _kinds_are_known(self) -> ParamsFile:
        """The names that say which class checks an entry: a scene's kind, a peer's controller, a descriptors key."""
        problems: list[str] = []
        for name, entry in self.scenes.items():
            kind = entry.get("kind")
            if kind is None:
                problems.append(f"scenes.{name}.kind: required key is missing")
            elif kind not in SCENES:
                problems.append(f"scenes.{name}.kind: unknown scene kind {kind!r} (known: {', '.join(SCENES.names())})")
        for name, entry in self.analytic_models.items():
            controller = entry.get("controller")
            if controller is None:
                problems.append(f"analytic_models.{name}.controller: required key is missing")
            elif controller not in PEERS:
                problems.append(
                    f"analytic_models.{name}.controller: unknown controller {controller!r} (known: {', '.join(PEERS)})"
                )
        problems += [f"descriptors.{key}: unknown key" for key in self.descriptors if key not in settings_keys()]
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _references_resolve(self) -> ParamsFile:
        problems: list[str] = []
        sources: dict[str, tuple[str, DatasetConfig | ImportConfig]] = {
            **{n: ("datasets", d) for n, d in self.datasets.items()},
            **{n: ("imports", d) for n, d in self.imports.items()},
        }
        for name in sorted(set(self.datasets) & set(self.imports)):
            # Both would write recordings/acquire/<name>.mcap.
            problems.append(f"imports.{name}: the name is also a dataset (datasets.{name})")
        for name, (section, ds) in sources.items():
            if ds.scene is not None and ds.scene not in self.scenes:
                problems.append(f"{section}.{name}.scene: unknown scene {ds.scene!r}")
            for d in ds.descriptors:
                if d not in DESCRIPTOR_NAMES:
                    problems.append(
                        f"{section}.{name}.descriptors: unknown descriptor {d!r} (known: {', '.join(DESCRIPTOR_NAMES)})"
                    )
        for name in sorted(set(self.models) & set(self.analytic_models)):
            problems.append(f"analytic_models.{name}: the name is also a model (models.{name})")
        for section, table in (
            ("experiments", self.experiments),
            ("two_stage_experiments", self.two_stage_experiments),
        ):
            for name, e in table.items():
                if e.model not in self.models and e.model not in self.analytic_models:
                    problems.append(f"{section}.{name}.model: unknown model {e.model!r}")
                if e.scene not in self.scenes:
                    problems.append(f"{section}.{name}.scene: unknown scene {e.scene!r}")
                fine = getattr(e, "fine_model", None)
                if fine is not None and fine not in self.models and fine not in self.analytic_models:
                    problems.append(f"{section}.{name}.fine_model: unknown model {fine!r}")
        for name in set(self.experiments) & set(self.two_stage_experiments):
            problems.append(f"two_stage_experiments.{name}: also an experiments entry (names must differ)")
        for section, name, perturbation in _perturbation_users(self):
            if perturbation not in self.perturbations:
                known = ", ".join(sorted(self.perturbations)) or "none"
                problems.append(
                    f"{section}.{name}.perturbation: unknown perturbation {perturbation!r} (known: {known})"
                )
        for name, ds in self.datasets.items():
            if ds.augment not in self.augmentations:
                known = ", ".join(sorted(self.augmentations)) or "none"
                problems.append(f"datasets.{name}.augment: unknown augmentation {ds.augment!r} (known: {known})")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _bounds_resolve(self) -> ParamsFile:
        problems: list[str] = []
        for name, b in self.bounds.items():
            if b.scene not in self.scenes:
                problems.append(f"bounds.{name}.scene: unknown scene {b.scene!r}")
            if b.dataset not in self.datasets:
                problems.append(f"bounds.{name}.dataset: unknown dataset {b.dataset!r}")
            elif self.datasets[b.dataset].scene != b.scene:
                problems.append(
                    f"bounds.{name}.dataset: dataset {b.dataset!r} is of scene "
                    f"{self.datasets[b.dataset].scene!r}, not {b.scene!r}"
                )
            if b.experiment in self.two_stage_experiments:
                problems.append(
                    f"bounds.{name}.experiment: {b.experiment!r} is a two_stage_experiments entry; "
                    f"name an experiments entry (its servo sets the floor)"
                )
            elif b.experiment not in self.experiments:
                problems.append(f"bounds.{name}.experiment: unknown experiment {b.experiment!r}")
            elif self.experiments[b.experiment].scene != b.scene:
                problems.append(
                    f"bounds.{name}.experiment: experiment {b.experiment!r} is in scene "
                    f"{self.experiments[b.experiment].scene!r}, not {b.scene!r}"
                )
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _domains_resolve(self) -> ParamsFile:
        problems: list[str] = []
        known = {**self.experiments, **self.two_stage_experiments}
        for name, d in self.convergence_domains.items():
            missing = [e for e in d.experiments if e not in known]
            if missing:
                problems.append(f"convergence_domains.{name}.experiments: unknown experiment(s) {missing}")
                continue
            if d.best is not None and d.best not in d.experiments:
                problems.append(f"convergence_domains.{name}.best: {d.best!r} is not one of its experiments")
            if sorted(set(d.budgets)) != list(d.budgets):
                problems.append(f"convergence_domains.{name}.budgets: must increase, got {list(d.budgets)}")
            scenes = {known[e].scene for e in d.experiments}
            if len(scenes) > 1:
                problems.append(
                    f"convergence_domains.{name}.experiments: of several scenes {sorted(scenes)}; "
                    f"a domain compares controllers on the same start poses of one scene"
                )
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _tracking_resolve(self) -> ParamsFile:
        problems = _tracking_problems(self)
        if problems:
            raise ValueError("; ".join(problems))
        return self


def _tracking_problems(f: ParamsFile) -> list[str]:
    """The names a tracking experiment refers to (read from the raw entries: no module imported)."""
    problems: list[str] = []
    for name in sorted(set(f.tracking_experiments) & ({*f.experiments, *f.two_stage_experiments})):
        problems.append(f"tracking_experiments.{name}: also an experiments entry (names must differ)")
    for name, e in f.tracking_experiments.items():
        where = f"tracking_experiments.{name}"
        scene, target = e.get("scene"), e.get("target")
        if scene is not None and scene not in f.scenes:
            problems.append(f"{where}.scene: unknown scene {scene!r}")
        if target is not None and target not in f.targets:
            known = ", ".join(sorted(f.targets)) or "none"
            problems.append(f"{where}.target: unknown target {target!r} (known: {known})")
        positioners = e.get("positioners")
        for m in positioners if isinstance(positioners, list) else []:
            if m not in f.models and m not in f.analytic_models:
                problems.append(f"{where}.positioners: unknown model {m!r}")
    for name, entry in f.targets.items():
        if entry.get("kind") is None:
            problems.append(f"targets.{name}.kind: required key is missing")
    return problems


def _perturbation_users(f: ParamsFile) -> list[tuple[str, str, str]]:
    """(section, name, perturbation) of every dataset and experiment."""
    users = [("datasets", n, d.perturbation) for n, d in f.datasets.items()]
    users += [
        (section, n, e.perturbation)
        for section, table in (("experiments", f.experiments), ("two_stage_experiments", f.two_stage_experiments))
        for n, e in table.items()
    ]
    return users


# --------------------------------------------------------------------------- sections read when needed

# The sections and tables whose class is defined beside its code: section → (module, class).
# scenes (by kind), descriptors (by key) and analytic_models (by controller) find theirs in
# their registries.
SECTION_CLASSES: dict[str, tuple[str, str]] = {
    "camera": ("pipeline.camera", "CameraConfig"),
    "sensor": ("pipeline.camera", "SensorConfig"),
    "robot": ("pipeline.robots", "RobotConfig"),
    "arrival": ("pipeline.arrival", "ArrivalConfig"),
    "perturbations": ("pipeline.perturbations", "PerturbationConfig"),
    "augmentations": ("pipeline.perturbations.augment", "AugmentationConfig"),
    "models": ("pipeline.model", "NeuralModelConfig"),
    "velocity_robot": ("pipeline.robots.velocity", "VelocityRobotConfig"),
    "tracking": ("pipeline.tracking.settings", "TrackingConfig"),
    "tracking_experiments": ("pipeline.tracking.settings", "TrackingExperimentConfig"),
}
TABLES = (
    "scenes",
    "descriptors",
    "perturbations",
    "augmentations",
    "models",
    "analytic_models",
    "targets",
    "tracking_experiments",
)


def section_class(section: str, key: str | None = None, entry: Mapping[str, Any] | None = None) -> type[Section]:
    """The class that checks ``section`` (or its entry ``key``, raw ``entry``): importing its module."""
    if section == "scenes":
        return scene_settings_class(str((entry or {})["kind"]))
    if section == "analytic_models":
        cls: type[Section] = CONTROLLERS[str((entry or {})["controller"])].meta["settings"]
        return cls
    if section == "descriptors":
        return descriptor_settings_class(descriptor_for_key(str(key)))
    if section == "targets":
        __import__("pipeline.tracking.target")
        return sys.modules["pipeline.tracking.target"].target_class(str((entry or {})["kind"]))  # type: ignore[no-any-return]
    module, name = SECTION_CLASSES[section]
    __import__(module)  # as pipeline.registry imports: python -X importtime notes it
    found: type[Section] = getattr(sys.modules[module], name)
    return found


class Table(Mapping[str, T], Generic[T]):
    """A params table whose entries are checked when first read (``params.scenes["valve"]``).

    Its keys are known without checking anything; ``in`` and iteration read only those.
    """

    def __init__(self, params: Params, section: str) -> None:
        self._params = params
        self._section = section

    def __getitem__(self, name: str) -> T:
        if name not in self._params._raw_table(self._section):
            raise KeyError(name)
        entry: T = self._params._entry(self._section, name)
        return entry

    def __contains__(self, name: object) -> bool:
        return name in self._params._raw_table(self._section)

    def __iter__(self) -> Iterator[str]:
        return iter(self._params._raw_table(self._section))

    def __len__(self) -> int:
        return len(self._params._raw_table(self._section))

    def __repr__(self) -> str:
        return f"Table({self._section}: {', '.join(self)})"


class DescriptorsSettings:
    """``params.descriptors``: each key's settings, checked when first read (``.moments``, ``["points"]``)."""

    def __init__(self, params: Params) -> None:
        self._params = params

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_"):
            raise AttributeError(key)
        if key not in settings_keys():
            raise AttributeError(f"descriptors has no key {key!r} (known: {', '.join(settings_keys())})")
        return self._params._entry("descriptors", key)

    def __getitem__(self, key: str) -> Any:
        return getattr(self, key)


class Params:
    """The whole of ``params.yaml``: the sections defined in this module checked on load, each
    other section and table entry checked when first read (and kept).

    ``camera``, ``sensor``, ``robot``: the section; ``scenes``, ``perturbations``, ``models``,
    ``analytic_models``: a :class:`Table` of entries; ``descriptors``: each key's settings.
    """

    def __init__(self, file: ParamsFile, path: Path = DEFAULT_PARAMS) -> None:
        self._file = file
        self.path = Path(path)
        self._checked: dict[tuple[str, str | None], Any] = {}

    # -- what was checked on load
    @property
    def servo(self) -> ServoConfig:
        return self._file.servo

    @property
    def datasets(self) -> dict[str, DatasetConfig]:
        return self._file.datasets

    @property
    def imports(self) -> dict[str, ImportConfig]:
        return self._file.imports

    @property
    def experiments(self) -> dict[str, ExperimentConfig]:
        return self._file.experiments

    @property
    def two_stage_experiments(self) -> dict[str, TwoStageExperimentConfig]:
        return self._file.two_stage_experiments

    @property
    def bounds(self) -> dict[str, BoundConfig]:
        return self._file.bounds

    @property
    def convergence_domains(self) -> dict[str, ConvergenceDomainConfig]:
        return self._file.convergence_domains

    # -- what is checked when first read
    @property
    def camera(self) -> CameraConfig:
        cfg: CameraConfig = self._entry("camera", None)
        return cfg

    @property
    def sensor(self) -> SensorConfig:
        cfg: SensorConfig = self._entry("sensor", None)
        return cfg

    @property
    def robot(self) -> RobotConfig:
        cfg: RobotConfig = self._entry("robot", None)
        return cfg

    @property
    def arrival(self) -> ArrivalConfig:
        cfg: ArrivalConfig = self._entry("arrival", None)
        return cfg

    @property
    def scenes(self) -> Table[Any]:
        return Table(self, "scenes")

    @property
    def descriptors(self) -> DescriptorsSettings:
        return DescriptorsSettings(self)

    @property
    def perturbations(self) -> Table[PerturbationConfig]:
        return Table(self, "perturbations")

    @property
    def augmentations(self) -> Table[AugmentationConfig]:
        return Table(self, "augmentations")

    @property
    def models(self) -> Table[NeuralModelConfig]:
        return Table(self, "models")

    @property
    def analytic_models(self) -> Table[Any]:
        return Table(self, "analytic_models")

    @property
    def velocity_robot(self) -> VelocityRobotConfig:
        cfg: VelocityRobotConfig = self._entry("velocity_robot", None)
        return cfg

    @property
    def tracking(self) -> TrackingConfig:
        cfg: TrackingConfig = self._entry("tracking", None)
        return cfg

    @property
    def targets(self) -> Table[Any]:
        return Table(self, "targets")

    @property
    def tracking_experiments(self) -> Table[TrackingExperimentConfig]:
        return Table(self, "tracking_experiments")

    def tracking_experiment(self, name: str) -> TrackingExperimentConfig:
        return _lookup(self.tracking_experiments, name, "tracking_experiments")

    def _raw_table(self, section: str) -> dict[str, Any]:
        table: dict[str, Any] = getattr(self._file, section)
        return table

    def _entry(self, section: str, key: str | None) -> Any:
        """The checked section (``key`` None) or table entry, checked now if it was not yet."""
        if (section, key) in self._checked:
            return self._checked[(section, key)]
        raw = getattr(self._file, section) if key is None else self._raw_table(section).get(key, {})
        try:
            cls = section_class(section, key, raw)
        except LookupError as err:  # a tag no class answers to (a target's kind)
            raise ParamsError(f"{self.path}: {section}.{key}.kind: {err.args[0]}") from None
        if section == "tracking_experiments" and isinstance(raw, dict):
            # its ``tracking`` starts from the top-level section, keys one by one, parts too
            merged_tracking = sys.modules["pipeline.tracking.settings"].merged_tracking
            raw = {**raw, "tracking": merged_tracking(self._file.tracking, raw.get("tracking", {}))}
        where = (section,) if key is None else (section, key)
        try:
            value = cls.model_validate(raw)
        except ValidationError as err:
            raise ParamsError(_format_validation_error(self.path, err, where)) from None
        problems = _entry_problems(self, section, str(key), value) if key is not None else []
        if problems:
            raise ParamsError(_one_line([f"{self.path}: {p}" for p in problems]))
        self._checked[(section, key)] = value
        return value

    def check_all(self) -> Params:
        """Check every section and entry now (importing every module they name); one line for all problems."""
        lines: list[str] = []
        for attempt in self._every_check():
            try:
                attempt()
            except ParamsError as err:
                lines.append(str(err))
        if lines:
            raise ParamsError(_one_line(lines))
        return self

    def _every_check(self) -> list[Any]:
        checks: list[Any] = [
            lambda s=s: self._entry(s, None)
            for s in ("camera", "sensor", "robot", "arrival", "velocity_robot", "tracking")
        ]
        checks += [lambda k=k: self._entry("descriptors", k) for k in settings_keys()]
        for section in (t for t in TABLES if t != "descriptors"):
            checks += [lambda s=section, n=name: self._entry(s, n) for name in self._raw_table(section)]
        checks += [lambda s=s, n=n: self.perturbation_for(s, n) for s, n, _ in _perturbation_users(self._file)]
        checks += [lambda n=n: self.augmentation_for(n) for n in self._file.datasets]
        return checks

    def sections(self) -> dict[str, Any]:
        """Every section checked, by name (tables as ``{name: entry}``): the whole file, typed."""
        self.check_all()
        out: dict[str, Any] = {}
        for name in ParamsFile.model_fields:
            if name == "descriptors":
                out[name] = {k: self.descriptors[k] for k in settings_keys()}
            elif name in TABLES:
                out[name] = dict(getattr(self, name).items())
            else:
                out[name] = getattr(self, name)
        return out

    def replace(self, **sections: Any) -> Params:
        """These params with some of this module's sections replaced (e.g. ``experiments``)."""
        out = Params(self._file.model_copy(update=sections), self.path)
        out._checked = self._checked  # the other sections are the same
        return out

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Params) and self._file == other._file

    def __hash__(self) -> int:
        return id(self)

    def __repr__(self) -> str:
        return f"Params({self.path})"

    # -- look-ups that name the key when it is missing
    def perturbation(self, name: str) -> PerturbationConfig:
        return _lookup(self.perturbations, name, "perturbations")

    def perturbation_for(self, section: str, name: str) -> PerturbationConfig:
        """The perturbation of ``<section>.<name>`` (a dataset or an experiment), checked against its scene."""
        entry = self.datasets[name] if section == "datasets" else self.all_experiments()[name]
        p = self.perturbation(entry.perturbation)
        self._check_scene_takes(p, entry.scene, f"{section}.{name}.perturbation", f"perturbations.{entry.perturbation}")
        return p

    def augmentation(self, name: str) -> AugmentationConfig:
        return _lookup(self.augmentations, name, "augmentations")

    def augmentation_for(self, dataset: str) -> AugmentationConfig:
        """The augmentation of ``datasets.<dataset>``, checked against its scene."""
        d = self.datasets[dataset]
        a = self.augmentation(d.augment)
        self._check_scene_takes(a, d.scene, f"datasets.{dataset}.augment", f"augmentations.{d.augment}")
        return a

    def _check_scene_takes(self, p: PerturbationConfig | AugmentationConfig, scene: str, where: str, key: str) -> None:
        """Refuse defects the scene has not, or a light on a scene without relief (``key`` names ``p``)."""
        kind = self.scene(scene).kind
        problems: list[str] = []
        if p.defects is not None:
            missing = [d for d in p.defects.items if d not in defect_kinds(kind)]
            if missing:
                problems.append(
                    f"{where}: {key}.defects.items: the {kind} scene has no "
                    f"{', '.join(missing)} (its defects: {', '.join(defect_kinds(kind)) or 'none'})"
                )
        if p.lighting is not None and not lit(kind):
            problems.append(
                f"{where}: {key}.lighting: the {kind} scene has no relief to light (its dots shine by themselves)"
            )
        if problems:
            raise ParamsError(_one_line([f"{self.path}: {q}" for q in problems]))

    def bound(self, name: str) -> BoundConfig:
        return _lookup(self.bounds, name, "bounds")

    def convergence_domain(self, name: str) -> ConvergenceDomainConfig:
        return _lookup(self.convergence_domains, name, "convergence_domains")

    def dataset(self, name: str) -> DatasetConfig:
        return _lookup(self.datasets, name, "datasets")

    def source(self, name: str) -> DatasetConfig | ImportConfig:
        """The dataset ``name``: an acquisition (``datasets``) or an import (``imports``)."""
        if name in self.imports:
            return self.imports[name]
        if name in self.datasets:
            return self.datasets[name]
        known = ", ".join(sorted({*self.datasets, *self.imports})) or "none"
        raise ParamsError(f"params: no datasets.{name} or imports.{name} (known: {known})")

    def network(self, name: str) -> NeuralModelConfig:
        """``models.<name>``: a network."""
        return _lookup(self.models, name, "models")

    def model(self, name: str) -> Any:
        """``models.<name>`` (a network) or ``analytic_models.<name>`` (a peer controller)."""
        if name in self.analytic_models:
            return self.analytic_models[name]
        return _lookup(self.models, name, "models")

    def experiment(self, name: str) -> ExperimentConfig:
        if name in self.two_stage_experiments:
            return self.two_stage_experiments[name]
        return _lookup(self.experiments, name, "experiments")

    def all_experiments(self) -> dict[str, ExperimentConfig]:
        """Single- and two-stage experiments together, in params order."""
        return {**self.experiments, **self.two_stage_experiments}

    def scene(self, name: str) -> Any:
        return _lookup(self.scenes, name, "scenes")

    def descriptor(self, name: str) -> Descriptor:
        """The descriptor ``name`` with its settings from ``descriptors.<key>``."""
        return build_descriptor(name, self.descriptors[settings_key(name)])


def _entry_problems(params: Params, section: str, name: str, value: Any) -> list[str]:
    """What a table entry refers to that does not fit: a model's dataset, descriptor and sample counts."""
    if section not in ("models", "analytic_models"):
        return []
    sources: dict[str, tuple[str, DatasetConfig | ImportConfig]] = {
        **{n: ("datasets", d) for n, d in params.datasets.items()},
        **{n: ("imports", d) for n, d in params.imports.items()},
    }
    where, src = sources.get(value.dataset, ("datasets", None))
    if src is None:
        return [f"{section}.{name}.dataset: unknown dataset {value.dataset!r}"]
    if section == "analytic_models":
        if value.dataset not in params.datasets:
            return [
                f"analytic_models.{name}.dataset: a {value.controller} controller is built from a "
                f"simulated dataset (its scene's geometry); {value.dataset!r} is an import"
            ]
        return []
    problems = []
    if value.descriptor not in src.descriptors:
        problems.append(
            f"models.{name}.descriptor: {value.descriptor!r} is not featurized for dataset "
            f"{value.dataset!r} ({where}.{value.dataset}.descriptors: {src.descriptors})"
        )
    ds = params.datasets.get(value.dataset)
    if ds is not None and value.train_samples is not None and value.train_samples > ds.train:
        problems.append(
            f"models.{name}.train_samples: {value.train_samples} > datasets.{value.dataset}.train ({ds.train})"
        )
    if ds is not None:
        n = min(value.train_samples or ds.train, ds.train)
        fit = n - int(round(value.validation_fraction * n))
        if fit < MIN_FIT_SAMPLES:
            problems.append(
                f"models.{name}.validation_fraction: {value.validation_fraction:g} of the {n} training "
                f"samples leaves {fit} to fit (at least {MIN_FIT_SAMPLES})"
            )
    if ds is not None and value.test_samples is not None and value.test_samples > ds.test:
        problems.append(f"models.{name}.test_samples: {value.test_samples} > datasets.{value.dataset}.test ({ds.test})")
    return problems


def _lookup(table: Mapping[str, Any], name: str, section: str) -> Any:
    if name not in table:
        known = ", ".join(sorted(table)) or "none"
        raise ParamsError(f"params: no {section}.{name} (known: {known})")
    return table[name]


def _one_line(lines: list[str]) -> str:
    """One line: the first problem, then the others."""
    if len(lines) > 1:
        return f"{lines[0]} (and {len(lines) - 1} more: " + "; ".join(lines[1:]) + ")"
    return lines[0]


def _format_validation_error(path: Path, err: ValidationError, where: tuple[str, ...] = ()) -> str:
    """One line naming ``path`` and each problem's dotted key (below ``where``, the section checked)."""
    lines = []
    for e in err.errors():
        loc = [*where, *(str(p) for p in e["loc"])]
        key = ".".join(loc) or "<top level>"
        msg = e["msg"]
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif loc and loc[-1] == "[key]" and e["type"] == "string_pattern_mismatch":
            # a name that becomes a file name and a DVC stage name
            loc = loc[:-2] + [repr(loc[-2])]
            key = ".".join(loc)
            msg = f"not a name (letters, digits, '_' and '-', from a letter or digit: {NAME_PATTERN}); it names files"
        elif e["type"] == "missing":
            msg = "required key is missing"
        elif "input" in e and e["type"] != "value_error":
            msg = f"{msg} (got {e['input']!r})"
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if not e["loc"] and e["type"] == "value_error":
            # Cross-reference problems name their own keys, one a line.
            lines += [f"{path}: {problem}" for problem in msg.split("; ")]
            continue
        lines.append(f"{path}: {key}: {msg}")
    return _one_line(lines) if lines else f"{path}: invalid params"


def parse_params(data: Any, path: Path = DEFAULT_PARAMS, complete: bool = True) -> Params:
    """Check an already-parsed params mapping; errors name ``path`` and the key.

    ``complete``: every section now (importing every scene, descriptor and controller module);
    else this module's sections now and each other one when first read.
    """
    if not isinstance(data, dict):
        raise ParamsError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    try:
        params = Params(ParamsFile.model_validate(data), path)
    except ValidationError as err:
        raise ParamsError(_format_validation_error(path, err)) from None
    return params.check_all() if complete else params


MAX_YAML_BYTES = 16 * 2**20  # params.yaml has 20 kB; dvc.lock 140 kB


def read_yaml(path: Path, what: str = "params file") -> Any:
    """A YAML file as plain data, read as DVC reads params (ruamel.yaml, YAML 1.2, no duplicate keys)."""
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    try:
        if path.exists() and not path.is_file():  # a directory, a FIFO, /dev/zero: never read
            raise ParamsError(f"{path}: {what} is not a regular file")
        if path.is_file() and path.stat().st_size > MAX_YAML_BYTES:
            raise ParamsError(f"{path}: {what} of {path.stat().st_size:,} bytes (at most {MAX_YAML_BYTES:,})")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParamsError(f"{path}: {what} not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ParamsError(f"{path}: cannot be read ({type(err).__name__}: {err})") from None
    try:
        data = YAML(typ="safe", pure=True).load(text)
    except YAMLError as err:
        problem = " ".join(str(err).split())  # one line
        raise ParamsError(f"{path}: not valid YAML: {problem}") from None
    except RecursionError:
        raise ParamsError(f"{path}: not valid YAML: nested too deeply") from None
    check_tree(data, path, ParamsError)
    return data


def load_params(path: Path | str = DEFAULT_PARAMS, complete: bool = True) -> Params:
    """Read and check ``params.yaml`` (``complete``: as :func:`parse_params`)."""
    path = Path(path)
    return parse_params(read_yaml(path), path, complete)
