"""``params.yaml``, typed: :class:`Params` assembles the sections and checks that they refer to
each other correctly.

Every knob of the pipeline lives in ``params.yaml``. A section is defined beside the code it
configures (``camera``/``sensor`` in :mod:`pipeline.camera`, ``robot`` in :mod:`pipeline.robots`,
``scenes.<name>`` in its scene module, ``descriptors.<key>`` in its descriptor module, ``servo``
in :mod:`pipeline.servo.settings`); datasets, imports, models and experiments are here. Every
section is read strictly (:class:`pipeline.settings.Section`): an unknown key, a wrong type, a
non-finite number or an out-of-range value raises :class:`~pipeline.errors.ParamsError` with a
message that names the file and the dotted key (``models.points4_points.hidden.0``).

The file itself is read with the YAML parser DVC uses (ruamel.yaml, YAML 1.2), refusing
duplicate keys, so DVC and the pipeline always read the same values.

The top-level ``servo`` section holds the defaults of every experiment's ``servo`` (and a
two-stage experiment's ``fine_servo``); an experiment's own ``servo`` overrides single keys.

Units are in the key names: ``_mm`` millimetres, ``_deg`` degrees, ``_px`` pixels,
``_grey`` 8-bit grey levels.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag, ValidationError, create_model, model_validator

from pipeline.arrival import ArrivalConfig
from pipeline.camera import CameraConfig, SensorConfig
from pipeline.controllers import CONTROLLERS
from pipeline.descriptors import DESCRIPTOR_NAMES, DESCRIPTORS, build_descriptor, settings_key
from pipeline.errors import ParamsError
from pipeline.perturbations import UNPERTURBED, PerturbationConfig
from pipeline.robots import RobotConfig
from pipeline.scenes import SCENES, defect_kinds, lit, settings_union
from pipeline.servo.settings import ServoConfig
from pipeline.settings import Section

DEFAULT_PARAMS = Path("params.yaml")

CameraName = Literal["left", "right"]

SceneConfig = settings_union()


def _descriptors_section() -> type[Section]:
    """``descriptors``: one settings section per key that a registered descriptor reads."""
    fields: dict[str, Any] = {}
    for entry in DESCRIPTORS.entries():
        key = entry.meta.get("settings_key", entry.name)
        cls = entry.meta["settings"]
        fields.setdefault(key, (cls, Field(default_factory=cls)))
    return create_model(
        "DescriptorsConfig", __base__=Section, __doc__="``descriptors``: every descriptor's settings.", **fields
    )


DescriptorsConfig = _descriptors_section()


# --------------------------------------------------------------------------- data


class DatasetConfig(Section):
    """One acquisition: a scene, a pose range and sample counts (``acquire@<dataset>``)."""

    scene: str
    seed: int = Field(ge=0)
    train: int = Field(ge=1, le=1_000_000)
    test: int = Field(ge=1, le=1_000_000)
    translation_mm: float = Field(gt=0, le=1000)
    rotation_deg: float = Field(gt=0, le=45)
    rotation_center_mm: float = Field(ge=0, le=10_000)
    descriptors: list[str] = Field(min_length=1)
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


class ImportTopics(Section):
    """Topic names of a foreign recording: images per camera and the tool pose."""

    left: str = Field(min_length=1)
    right: str | None = Field(None, min_length=1)  # None: a mono recording
    pose: str = Field(min_length=1)


class ReferenceSelector(Section):
    """Which stereo pair is the reference: its ``index`` (in stamp order, after pairing), or
    the pair nearest the stamp of the one message on ``topic`` (a marker published when the
    robot was at the reference pose)."""

    index: int | None = Field(None, ge=0)
    topic: str | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _exactly_one(self) -> "ReferenceSelector":
        if (self.index is None) == (self.topic is None):
            raise ValueError("give exactly one of index or topic")
        return self


class RigInTool(Section):
    """The rig frame (OpenCV axes, midway between the cameras) in the frame the pose topic
    reports, as ``Trans(translation_mm) · R(rotation_deg)`` with the displacement's Euler order."""

    translation_mm: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)
    rotation_deg: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3)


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
    seed: int = Field(0, ge=0)  # of the random train/test split
    scene: str | None = None  # what the camera looked at, if it is also a simulated scene
    descriptors: list[str] = Field(min_length=1)


# --------------------------------------------------------------------------- learning


ModelConfig = CONTROLLERS["neural"].meta["settings"]  # ``models.<name>``: the paper's networks


def _analytic_union() -> Any:
    """One ``analytic_models.<name>`` entry: a peer controller's settings, told apart by ``controller``."""
    classes = [(e.meta["settings"], e.name) for e in CONTROLLERS.entries() if e.name != "neural"]
    members = tuple(Annotated[cls, Tag(name)] for cls, name in classes)
    return Annotated[
        Union[members],
        Discriminator(lambda v: v.get("controller") if isinstance(v, dict) else getattr(v, "controller", None)),
    ]  # type: ignore[valid-type]


AnalyticModelConfig = _analytic_union()


# --------------------------------------------------------------------------- servo trials


class ExperimentConfig(Section):
    """Servo trials of one model in one scene (``evaluate@<experiment>``)."""

    model: str
    scene: str
    paper_table: Literal["table1", "table2", "table3", "table4"] | None = None
    ratios: list[Annotated[float, Field(gt=0, le=20)]] = Field(default_factory=lambda: [1.0])
    trials: int = Field(100, ge=1, le=100_000)
    seed: int = Field(0, ge=0)
    perturbation: str = Field(UNPERTURBED, min_length=1)  # perturbations.<name> the trials run under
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
    # uncertain), the fine law's own checks judging the end
    hand_over: Literal["converged", "settled"] = "converged"

    @model_validator(mode="after")
    def _coarse_hands_over(self) -> "TwoStageExperimentConfig":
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

    experiments: list[str] = Field(min_length=1)
    ratios: list[Annotated[float, Field(gt=0, le=20)]] = Field(min_length=1)
    trials: int = Field(40, ge=1, le=100_000)
    seed: int = Field(0, ge=0)
    budgets: list[Annotated[int, Field(ge=1, le=10_000)]] = Field(default_factory=lambda: [10, 20, 30], min_length=1)
    best: str | None = None


class Params(Section):
    """The whole of ``params.yaml``."""

    camera: CameraConfig = CameraConfig()
    sensor: SensorConfig = SensorConfig()
    robot: RobotConfig = RobotConfig()
    servo: ServoConfig = ServoConfig()  # every experiment's defaults
    arrival: ArrivalConfig = ArrivalConfig()  # the box a trial's true final pose must be in: arrived
    scenes: dict[str, SceneConfig]
    datasets: dict[str, DatasetConfig]
    imports: dict[str, ImportConfig] = Field(default_factory=dict)
    descriptors: DescriptorsConfig = DescriptorsConfig()
    # the simulator's perturbations (pipeline/perturbations): a dataset's or an experiment's own, by name
    perturbations: dict[str, PerturbationConfig] = Field(default_factory=dict)
    models: dict[str, ModelConfig]
    # the analytic peers (ibvs, pbvs, photometric): no learning, built from a dataset's reference
    # frame by a stage of their own, build, since they have no learning curve
    analytic_models: dict[str, AnalyticModelConfig] = Field(default_factory=dict)
    experiments: dict[str, ExperimentConfig] = Field(default_factory=dict)
    two_stage_experiments: dict[str, TwoStageExperimentConfig] = Field(default_factory=dict)
    bounds: dict[str, BoundConfig] = Field(default_factory=dict)
    convergence_domains: dict[str, ConvergenceDomainConfig] = Field(default_factory=dict)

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
    def _references_resolve(self) -> "Params":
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
        for name, m in {**self.models, **self.analytic_models}.items():
            section, src = sources.get(m.dataset, ("datasets", None))
            if src is None:
                where = "models" if name in self.models else "analytic_models"
                problems.append(f"{where}.{name}.dataset: unknown dataset {m.dataset!r}")
                continue
            if m.controller != "neural":
                if m.dataset not in self.datasets:
                    problems.append(
                        f"analytic_models.{name}.dataset: a {m.controller} controller is built from a "
                        f"simulated dataset (its scene's geometry); {m.dataset!r} is an import"
                    )
                continue
            if m.descriptor not in src.descriptors:
                problems.append(
                    f"models.{name}.descriptor: {m.descriptor!r} is not featurized for dataset "
                    f"{m.dataset!r} ({section}.{m.dataset}.descriptors: {src.descriptors})"
                )
            ds = self.datasets.get(m.dataset)
            if ds is not None and m.train_samples is not None and m.train_samples > ds.train:
                problems.append(
                    f"models.{name}.train_samples: {m.train_samples} > datasets.{m.dataset}.train ({ds.train})"
                )
            if ds is not None and m.test_samples is not None and m.test_samples > ds.test:
                problems.append(f"models.{name}.test_samples: {m.test_samples} > datasets.{m.dataset}.test ({ds.test})")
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
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _perturbations_resolve(self) -> "Params":
        problems: list[str] = []
        users = [("datasets", n, d.scene, d.perturbation) for n, d in self.datasets.items()]
        users += [
            (section, n, e.scene, e.perturbation)
            for section, table in (
                ("experiments", self.experiments),
                ("two_stage_experiments", self.two_stage_experiments),
            )
            for n, e in table.items()
        ]
        for section, name, scene, perturbation in users:
            where = f"{section}.{name}.perturbation"
            p = self.perturbations.get(perturbation)
            if p is None:
                known = ", ".join(sorted(self.perturbations)) or "none"
                problems.append(f"{where}: unknown perturbation {perturbation!r} (known: {known})")
                continue
            kind = self.scenes[scene].kind if scene in self.scenes else None
            if kind is None:
                continue  # named by _references_resolve
            if p.defects is not None:
                missing = [d for d in p.defects.items if d not in defect_kinds(kind)]
                if missing:
                    problems.append(
                        f"{where}: perturbations.{perturbation}.defects.items: the {kind} scene has no "
                        f"{', '.join(missing)} (its defects: {', '.join(defect_kinds(kind)) or 'none'})"
                    )
            if p.lighting is not None and not lit(kind):
                problems.append(
                    f"{where}: perturbations.{perturbation}.lighting: the {kind} scene has no relief "
                    f"to light (its dots shine by themselves)"
                )
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def perturbation(self, name: str) -> PerturbationConfig:
        return _lookup(self.perturbations, name, "perturbations")

    @model_validator(mode="after")
    def _bounds_resolve(self) -> "Params":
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

    def bound(self, name: str) -> BoundConfig:
        return _lookup(self.bounds, name, "bounds")

    @model_validator(mode="after")
    def _domains_resolve(self) -> "Params":
        problems: list[str] = []
        known = self.all_experiments()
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

    def convergence_domain(self, name: str) -> ConvergenceDomainConfig:
        return _lookup(self.convergence_domains, name, "convergence_domains")

    # Look-ups that name the key when it is missing.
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

    def descriptor(self, name: str) -> Any:
        """The descriptor ``name`` with its settings from ``descriptors.<key>``."""
        return build_descriptor(name, getattr(self.descriptors, settings_key(name)))


def _lookup(table: dict[str, Any], name: str, section: str) -> Any:
    try:
        return table[name]
    except KeyError:
        known = ", ".join(sorted(table)) or "none"
        raise ParamsError(f"params: no {section}.{name} (known: {known})") from None


def _format_validation_error(path: Path, err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        loc = [str(p) for p in e["loc"]]
        # A tagged union inserts the tag (e.g. 'points4') into the location; drop it so the
        # dotted path is the key the user wrote.
        if len(loc) >= 3 and loc[2] in _union_tags().get(loc[0], ()):
            del loc[2]
        key = ".".join(loc) or "<top level>"
        msg = e["msg"]
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "missing":
            msg = "required key is missing"
        elif "input" in e and e["type"] != "value_error":
            msg = f"{msg} (got {e['input']!r})"
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if not loc and e["type"] == "value_error":
            # Cross-reference problems name their own keys, one a line.
            lines += [f"{path}: {problem}" for problem in msg.split("; ")]
            continue
        lines.append(f"{path}: {key}: {msg}")
    # One line: the first problem, then the keys of the others.
    if len(lines) > 1:
        return f"{lines[0]} (and {len(lines) - 1} more: " + "; ".join(lines[1:]) + ")"
    return lines[0] if lines else f"{path}: invalid params"


def _union_tags() -> dict[str, set[str]]:
    """The tags of the sections whose entries are tagged unions (a scene's kind, a peer's controller)."""
    return {"scenes": set(SCENES.names()), "analytic_models": set(CONTROLLERS.names()) - {"neural"}}


def parse_params(data: Any, path: Path = DEFAULT_PARAMS) -> Params:
    """Validate an already-parsed params mapping; errors name ``path`` and the key."""
    if not isinstance(data, dict):
        raise ParamsError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    try:
        return Params.model_validate(data)
    except ValidationError as err:
        raise ParamsError(_format_validation_error(path, err)) from None


def read_yaml(path: Path, what: str = "params file") -> Any:
    """A YAML file as plain data, read as DVC reads params (ruamel.yaml, YAML 1.2, no duplicate keys)."""
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParamsError(f"{path}: {what} not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ParamsError(f"{path}: cannot be read ({type(err).__name__}: {err})") from None
    try:
        return YAML(typ="safe", pure=True).load(text)
    except YAMLError as err:
        problem = " ".join(str(err).split())  # one line
        raise ParamsError(f"{path}: not valid YAML: {problem}") from None


def load_params(path: Path | str = DEFAULT_PARAMS) -> Params:
    """Read and validate ``params.yaml``."""
    path = Path(path)
    return parse_params(read_yaml(path), path)
