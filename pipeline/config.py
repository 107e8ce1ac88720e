"""Typed models of ``params.yaml``.

Every knob of the pipeline lives in ``params.yaml`` and is validated here on load: an unknown
key, a wrong type or an out-of-range value raises :class:`~pipeline.errors.ParamsError` with a
message that names the file and the dotted key (``models.points4_points.hidden.0``).

Units are in the key names: ``_mm`` millimetres, ``_deg`` degrees, ``_px`` pixels,
``_grey`` 8-bit grey levels.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pipeline.errors import ParamsError

DEFAULT_PARAMS = Path("params.yaml")

CameraName = Literal["left", "right"]


class _Strict(BaseModel):
    """Base for every params section: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# --------------------------------------------------------------------------- sensor side


class CameraConfig(_Strict):
    """One pinhole camera model, used by both cameras of the parallel stereo rig."""

    width_px: int = Field(128, ge=16, le=4096)
    height_px: int = Field(128, ge=16, le=4096)
    focal_length_px: float = Field(150.0, gt=0)
    stereo_baseline_mm: float = Field(100.0, ge=0)


class SensorConfig(_Strict):
    """Simulated image sensor: what makes a rendered image look like a camera's."""

    noise_std_grey: float = Field(2.0, ge=0, le=64)
    gain_std: float = Field(0.02, ge=0, le=0.5)
    offset_std_grey: float = Field(2.0, ge=0, le=64)


class RobotConfig(_Strict):
    """Robot backend and, for the simulator, its repeatability noise on every move."""

    backend: str = Field("sim", min_length=1)
    options: dict[str, Any] = Field(default_factory=dict)
    repeatability_mm: float = Field(0.02, ge=0, le=10)
    repeatability_deg: float = Field(0.005, ge=0, le=5)


# --------------------------------------------------------------------------- scenes


class Points4Scene(_Strict):
    """The paper's section 2 scene: four bright dots, a square in front of the camera."""

    kind: Literal["points4"]
    distance_mm: float = Field(750.0, gt=0)
    side_mm: float = Field(100.0, gt=0)
    depth_offset_mm: float = Field(100.0, ge=0)
    planar: bool = False
    dot_radius_mm: float = Field(10.0, gt=0)
    background_grey: float = Field(30.0, ge=0, le=255)
    dot_grey: float = Field(220.0, ge=0, le=255)


class ValveScene(_Strict):
    """Sections 3–4: a dark water valve on a bright back-lit table (dimensions at scale 1)."""

    kind: Literal["valve"]
    distance_mm: float = Field(550.0, gt=0)  # table surface, from the reference pose
    scale: float = Field(1.0, gt=0.1, le=5)  # resizes the whole valve
    yaw_deg: float = Field(0.0, ge=-180, le=180)  # the valve's turn on the table
    body_diameter_mm: float = Field(70.0, gt=0)
    pipe_diameter_mm: float = Field(36.0, gt=0)
    pipe_length_mm: float = Field(230.0, gt=0)  # tip to tip
    pipe_height_mm: float = Field(40.0, gt=0)  # pipe axis above the table
    nut_diameter_mm: float = Field(54.0, gt=0)  # hexagon across corners
    nut_length_mm: float = Field(22.0, gt=0)
    stem_diameter_mm: float = Field(16.0, gt=0)
    wheel_height_mm: float = Field(140.0, gt=0)
    wheel_diameter_mm: float = Field(120.0, gt=0)
    wheel_rim_mm: float = Field(10.0, gt=0)
    spokes: int = Field(4, ge=0, le=12)
    drain_plug: bool = True
    object_grey: float = Field(40.0, ge=0, le=255)
    table_grey: float = Field(225.0, ge=0, le=255)
    backlight_falloff: float = Field(0.12, ge=0, lt=1)  # relative drop at 300 mm from the centre
    table_seed: int = Field(0, ge=0)


class CylinderHeadScene(_Strict):
    """Section 4: the deck face of a cylinder head seen from close range, coarsely textured."""

    kind: Literal["cylinder_head"]
    distance_mm: float = Field(550.0, gt=0)  # deck face, from the reference pose
    yaw_deg: float = Field(0.0, ge=-180, le=180)
    length_mm: float = Field(900.0, gt=0)
    width_mm: float = Field(760.0, gt=0)
    chambers: int = Field(4, ge=1, le=8)
    chamber_pitch_mm: float = Field(100.0, gt=0)
    chamber_diameter_mm: float = Field(80.0, gt=0)
    chamber_depth_mm: float = Field(22.0, gt=0)
    valve_seat_diameter_mm: float = Field(28.0, gt=0)
    bolt_hole_diameter_mm: float = Field(14.0, gt=0)
    port_diameter_mm: float = Field(20.0, gt=0)
    rib_heights_mm: list[Annotated[float, Field(gt=0, le=200)]] = Field(default_factory=lambda: [16.0, 28.0, 40.0])
    surface_grey: float = Field(135.0, ge=0, le=255)
    background_grey: float = Field(25.0, ge=0, le=255)
    texture_seed: int = Field(7, ge=0)
    texture_contrast: float = Field(0.2, ge=0, le=1)  # relative std of the surface albedo
    texture_scale_mm: float = Field(25.0, gt=0)  # size of the coarse texture blobs


SceneConfig = Annotated[Union[Points4Scene, ValveScene, CylinderHeadScene], Field(discriminator="kind")]


# --------------------------------------------------------------------------- data


class DatasetConfig(_Strict):
    """One acquisition: a scene, a pose range and sample counts (``acquire@<dataset>``)."""

    scene: str
    seed: int = Field(ge=0)
    train: int = Field(ge=1, le=1_000_000)
    test: int = Field(ge=1, le=1_000_000)
    translation_mm: float = Field(gt=0, le=1000)
    rotation_deg: float = Field(gt=0, le=45)
    rotation_center_mm: float = Field(ge=0, le=10_000)
    descriptors: list[str] = Field(min_length=1)


class ImportTopics(_Strict):
    """Topic names of a foreign recording: images per camera and the tool pose."""

    left: str = Field(min_length=1)
    right: str | None = Field(None, min_length=1)  # None: a mono recording
    pose: str = Field(min_length=1)


class ReferenceSelector(_Strict):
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


class RigInTool(_Strict):
    """The rig frame (OpenCV axes, midway between the cameras) in the frame the pose topic
    reports, as ``Trans(translation_mm) · R(rotation_deg)`` with the displacement's Euler order."""

    translation_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)


class ImportConfig(_Strict):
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


class PointsDescriptorConfig(_Strict):
    """Blob centroids matched to the reference points (section 2)."""

    source: Literal["image", "projection"] = "image"
    min_area_px: int = Field(2, ge=1)
    window_px: int = Field(4, ge=1, le=32)


class FourierDescriptorConfig(_Strict):
    """Fourier descriptors of the outer contour (section 3.2)."""

    harmonics: int = Field(16, ge=1, le=128)  # D_-16 … D_16
    samples: int = Field(512, ge=16, le=8192)  # equidistant contour points
    block_px: int = Field(63, ge=3, le=1023)  # adaptive-threshold neighbourhood (made odd)
    offset_grey: float = Field(10.0, ge=0, le=255)  # how much darker than its surround
    min_area_px: int = Field(30, ge=1)
    upsample: int = Field(1, ge=1, le=8)  # threshold an enlarged image: sub-pixel contour


class MomentsDescriptorConfig(_Strict):
    """Geometric moments of the gradient image (sections 4.3–4.4), for every moments variant."""

    noise_floor: float = Field(0.0, ge=0, le=20)  # × median gradient, subtracted; 0 = as the paper


class CorrelationDescriptorConfig(_Strict):
    """Four reference windows found again by normalised correlation (section 5)."""

    window_px: int = Field(16, ge=4, le=64)
    search_px: int = Field(32, ge=6, le=128)
    grid_step_px: int = Field(4, ge=1, le=32)  # where candidate windows are tried
    min_texture_grey: float = Field(4.0, ge=0)  # a window's grey-level std, at least
    min_correlation: float = Field(0.5, ge=-1, le=1)  # below this a match is lost

    @model_validator(mode="after")
    def _search_holds_window(self) -> "CorrelationDescriptorConfig":
        if self.search_px < self.window_px + 4:
            raise ValueError(f"search_px ({self.search_px}) must exceed window_px ({self.window_px}) by 4 or more")
        return self


class DescriptorsConfig(_Strict):
    points: PointsDescriptorConfig = PointsDescriptorConfig()
    fourier: FourierDescriptorConfig = FourierDescriptorConfig()
    moments: MomentsDescriptorConfig = MomentsDescriptorConfig()
    correlation: CorrelationDescriptorConfig = CorrelationDescriptorConfig()


# --------------------------------------------------------------------------- learning


class ModelConfig(_Strict):
    """One MLP: its training data, architecture and optimiser (``train@<model>``)."""

    dataset: str
    descriptor: str
    cameras: list[CameraName] = Field(default_factory=lambda: ["left"], min_length=1)
    hidden: list[Annotated[int, Field(ge=1, le=4096)]] = Field(default_factory=lambda: [30])
    activation: Literal["tanh", "relu", "sigmoid", "sine"] = "tanh"
    # quickprop: the paper's optimiser (section 4.6; pipeline/optim.py), full batch like lbfgs;
    # learning_rate is its gradient-descent ε, max_growth_factor its μ.
    optimizer: Literal["adam", "lbfgs", "sgd", "quickprop"] = "adam"
    learning_rate: float = Field(3e-3, gt=0, le=10)
    max_growth_factor: float = Field(1.75, gt=1, le=10)  # Quickprop's μ (Fahlman 1988); others ignore it
    epochs: int = Field(2000, ge=1, le=1_000_000)
    batch_size: int = Field(64, ge=1)
    weight_decay: float = Field(0.0, ge=0)
    validation_fraction: float = Field(0.1, ge=0, lt=1)
    train_samples: int | None = Field(None, ge=1)
    test_samples: int | None = Field(None, ge=1)
    seed: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _unique_cameras(self) -> "ModelConfig":
        if len(set(self.cameras)) != len(self.cameras):
            raise ValueError(f"cameras lists a camera twice: {self.cameras}")
        return self


class ServoConfig(_Strict):
    """The look-and-move loop of section 2.3."""

    gain: float = Field(1.0, gt=0, le=2)
    max_moves: int = Field(50, ge=1, le=10_000)
    stop_rule: Literal["mean_offset_change", "max_moves"] = "mean_offset_change"
    stop_threshold: float = Field(0.001, gt=0)
    # Under sensor noise the change of the mean offset never settles below the paper's
    # 0.001 px; a trial also stops once that change has not decreased for stall_moves
    # consecutive moves ("no further convergence could be observed", paper §3.4).
    # 0 keeps the paper's rule alone.
    stall_moves: int = Field(1, ge=0, le=100)
    # The paper's real-robot trials made a fixed number of moves (10) whatever the rule said;
    # then the rule only marks when a trial settled, and the trial goes on to max_moves.
    run_to_max_moves: bool = False
    # Gain for the moves made after the rule fired (run_to_max_moves): below 1 the loop
    # averages successive noisy estimates instead of chasing each one.
    settle_gain: float = Field(1.0, gt=0, le=2)
    # "harmonic": the j-th move after settling uses settle_gain / (j + 1), so the final pose is
    # the running average of the estimates (a Robbins–Monro schedule); "constant": settle_gain.
    settle_schedule: Literal["constant", "harmonic"] = "constant"
    # Subtract the network's output for the reference image itself (zero offsets), so that
    # the loop's fixed point is where the descriptors equal the reference's, not wherever the
    # network happens to output zero. False (default): the paper's servo. Measured: it does not
    # help, because the reference descriptor carries its own one-off sensor noise.
    subtract_reference_estimate: bool = False
    divergence_factor: float = Field(4.0, gt=1)
    # A settled trial is only "converged" if the network's final input lies among the inputs
    # it was trained on: its distance to the nearest training input (standardised inputs), in
    # units of the 99th percentile of that distance over the test split, is at most this.
    # Beyond, the network extrapolates and the loop has stalled at a false fixed point: the
    # trial ends as "extrapolated". None: no check (the paper's servo).
    max_input_distance_q99: float | None = Field(1.0, gt=0)
    max_step_mm: float = Field(400.0, gt=0)
    max_step_deg: float = Field(45.0, gt=0)


class ExperimentConfig(_Strict):
    """Servo trials of one model in one scene (``evaluate@<experiment>``)."""

    model: str
    scene: str
    paper_table: Literal["table1", "table2", "table3", "table4"] | None = None
    ratios: list[Annotated[float, Field(gt=0, le=20)]] = Field(default_factory=lambda: [1.0])
    trials: int = Field(100, ge=1, le=100_000)
    seed: int = Field(0, ge=0)
    servo: ServoConfig = ServoConfig()


class TwoStageExperimentConfig(ExperimentConfig):
    """Section 5: the coarse network (``model``) until its moves settle, then the fine one.

    ``evaluate_two_stage@<experiment>``. The trials start within ``ratios`` × the coarse
    model's ranges; the coarse stage follows ``servo`` (it hands over when its stopping rule
    fires, or at its ``max_moves``), the fine stage ``fine_servo``.
    """

    fine_model: str
    fine_servo: ServoConfig = ServoConfig()

    @model_validator(mode="after")
    def _coarse_hands_over(self) -> "TwoStageExperimentConfig":
        if self.servo.run_to_max_moves:
            raise ValueError("servo.run_to_max_moves: the coarse stage hands over when it settles; set it false")
        return self


class FiniteDifferenceSteps(_Strict):
    """Finite-difference step of each displacement axis (mm for tx–tz, degrees for rx–rz)."""

    tx: float = Field(gt=0, le=100, allow_inf_nan=False)
    ty: float = Field(gt=0, le=100, allow_inf_nan=False)
    tz: float = Field(gt=0, le=100, allow_inf_nan=False)
    rx: float = Field(gt=0, le=20, allow_inf_nan=False)
    ry: float = Field(gt=0, le=20, allow_inf_nan=False)
    rz: float = Field(gt=0, le=20, allow_inf_nan=False)


class BoundConfig(_Strict):
    """What the images and the robot allow in one scene (``bounds@<name>``, pipeline/bounds.py).

    ``dataset``: its ``rotation_center_mm`` parametrises the pose; ``experiment`` (an
    ``experiments`` entry): its servo gains set the robot's floor; ``steps``: the
    finite-difference steps, accepted when halving them changes the bound by at most
    ``linearity_tolerance`` (relative).
    """

    scene: str
    dataset: str
    experiment: str
    steps: FiniteDifferenceSteps
    linearity_tolerance: float = Field(0.25, gt=0, lt=1, allow_inf_nan=False)


class Params(_Strict):
    """The whole of ``params.yaml``."""

    camera: CameraConfig = CameraConfig()
    sensor: SensorConfig = SensorConfig()
    robot: RobotConfig = RobotConfig()
    scenes: dict[str, SceneConfig]
    datasets: dict[str, DatasetConfig]
    imports: dict[str, ImportConfig] = Field(default_factory=dict)
    descriptors: DescriptorsConfig = DescriptorsConfig()
    models: dict[str, ModelConfig]
    experiments: dict[str, ExperimentConfig] = Field(default_factory=dict)
    two_stage_experiments: dict[str, TwoStageExperimentConfig] = Field(default_factory=dict)
    bounds: dict[str, BoundConfig] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _references_resolve(self) -> "Params":
        from pipeline.descriptors import DESCRIPTOR_NAMES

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
                        f"{section}.{name}.descriptors: unknown descriptor {d!r} "
                        f"(known: {', '.join(DESCRIPTOR_NAMES)})"
                    )
        for name, m in self.models.items():
            section, src = sources.get(m.dataset, ("datasets", None))
            if src is None:
                problems.append(f"models.{name}.dataset: unknown dataset {m.dataset!r}")
            elif m.descriptor not in src.descriptors:
                problems.append(
                    f"models.{name}.descriptor: {m.descriptor!r} is not featurized for dataset "
                    f"{m.dataset!r} ({section}.{m.dataset}.descriptors: {src.descriptors})"
                )
            ds = self.datasets.get(m.dataset)
            if ds is not None and m.train_samples is not None and m.train_samples > ds.train:
                problems.append(
                    f"models.{name}.train_samples: {m.train_samples} > datasets.{m.dataset}.train"
                    f" ({ds.train})"
                )
            if ds is not None and m.test_samples is not None and m.test_samples > ds.test:
                problems.append(
                    f"models.{name}.test_samples: {m.test_samples} > datasets.{m.dataset}.test"
                    f" ({ds.test})"
                )
        for section, table in (("experiments", self.experiments), ("two_stage_experiments", self.two_stage_experiments)):
            for name, e in table.items():
                if e.model not in self.models:
                    problems.append(f"{section}.{name}.model: unknown model {e.model!r}")
                if e.scene not in self.scenes:
                    problems.append(f"{section}.{name}.scene: unknown scene {e.scene!r}")
                fine = getattr(e, "fine_model", None)
                if fine is not None and fine not in self.models:
                    problems.append(f"{section}.{name}.fine_model: unknown model {fine!r}")
        for name in set(self.experiments) & set(self.two_stage_experiments):
            problems.append(f"two_stage_experiments.{name}: also an experiments entry (names must differ)")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _bounds_resolve(self) -> "Params":
        problems: list[str] = []
        for name, b in self.bounds.items():
            if b.scene not in self.scenes:
                problems.append(f"bounds.{name}.scene: unknown scene {b.scene!r}")
            if b.dataset not in self.datasets:
                problems.append(f"bounds.{name}.dataset: unknown dataset {b.dataset!r}")
            elif self.datasets[b.dataset].scene != b.scene:
                problems.append(f"bounds.{name}.dataset: dataset {b.dataset!r} is of scene "
                                f"{self.datasets[b.dataset].scene!r}, not {b.scene!r}")
            if b.experiment in self.two_stage_experiments:
                problems.append(f"bounds.{name}.experiment: {b.experiment!r} is a two_stage_experiments entry; "
                                f"name an experiments entry (its servo sets the floor)")
            elif b.experiment not in self.experiments:
                problems.append(f"bounds.{name}.experiment: unknown experiment {b.experiment!r}")
            elif self.experiments[b.experiment].scene != b.scene:
                problems.append(f"bounds.{name}.experiment: experiment {b.experiment!r} is in scene "
                                f"{self.experiments[b.experiment].scene!r}, not {b.scene!r}")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def bound(self, name: str) -> BoundConfig:
        return _lookup(self.bounds, name, "bounds")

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

    def model(self, name: str) -> ModelConfig:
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
        if len(loc) >= 3 and loc[0] == "scenes" and loc[2] in _scene_kinds():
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
            msg = msg[len("Value error, "):]
        if not loc and e["type"] == "value_error":
            # Cross-reference problems name their own keys, one a line.
            lines += [f"{path}: {problem}" for problem in msg.split("; ")]
            continue
        lines.append(f"{path}: {key}: {msg}")
    return "\n".join(lines)


def _scene_kinds() -> set[str]:
    return {get_args(m.model_fields["kind"].annotation)[0] for m in get_args(get_args(SceneConfig)[0])}


def parse_params(data: Any, path: Path = DEFAULT_PARAMS) -> Params:
    """Validate an already-parsed params mapping; errors name ``path`` and the key."""
    if not isinstance(data, dict):
        raise ParamsError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    try:
        return Params.model_validate(data)
    except ValidationError as err:
        raise ParamsError(_format_validation_error(path, err)) from None


def load_params(path: Path | str = DEFAULT_PARAMS) -> Params:
    """Read and validate ``params.yaml``."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ParamsError(f"{path}: params file not found") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ParamsError(f"{path}: not valid YAML: {err}") from None
    return parse_params(data, path)
