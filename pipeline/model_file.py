"""A model file's JSON, ``data/models/<model>.json``: one pydantic schema, :class:`ModelFile`.

Train writes one beside the tensors (``<model>.safetensors``) for every model, a network's
(:mod:`pipeline.model`) or a peer controller's (:mod:`pipeline.controllers.reference`); the
servo reads it back. Its ``format`` key is the schema version: ``pipeline-mlp/2`` for a
network, ``pipeline-controller/1`` for a peer. The writer dumps through the same schema the
reader validates with, so validating a file and dumping it gives its bytes back
(:meth:`ModelFile.json_bytes`; ``tests/test_model_file.py``).

Every number is finite and within bounds that keep the servo's arithmetic finite, every name
a :data:`~pipeline.settings.Name`, every key known: a wrong, missing or unknown key is a
one-line error naming the file and the key (:func:`read_model_file`). What the schema cannot
know, the file's agreement with params, is checked where it is loaded as a controller
(:mod:`pipeline.controllers.loading`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Final, Literal

from pydantic import BaseModel, ConfigDict, Field, JsonValue, ValidationError, model_validator
from pydantic_core import InitErrorDetails

from pipeline.camera import CameraConfig
from pipeline.errors import ModelError
from pipeline.files import read_json, validated
from pipeline.io import json_bytes
from pipeline.settings import MAX_SEED, Name

Format = Literal["pipeline-mlp/2", "pipeline-controller/1"]  # the schema versions
MLP_FORMAT: Final = "pipeline-mlp/2"  # a network's (pipeline/model.py)
CONTROLLER_FORMAT: Final = "pipeline-controller/1"  # a peer controller's (pipeline/controllers/reference.py)
FORMATS: tuple[Format, ...] = (MLP_FORMAT, CONTROLLER_FORMAT)

CameraName = Literal["left", "right"]


def left_camera_only() -> list[CameraName]:
    """A model's default ``cameras``: the left camera alone."""
    return ["left"]


def both_cameras() -> list[CameraName]:
    """The default ``cameras`` of a law that needs both views: left and right."""
    return ["left", "right"]


MAX_COLUMNS = 4096  # a descriptor's values a camera, a network's inputs: far above any descriptor's

Bounded = Annotated[float, Field(ge=-1e9, le=1e9)]  # a descriptor value, an error (mm, deg): far below
NonNegative = Annotated[float, Field(ge=0, le=1e9)]
Axes6 = Annotated[list[Bounded], Field(min_length=6, max_length=6)]  # tx ty tz (mm) rx ry rz (deg)
Coordinate = Annotated[float, Field(ge=-1e6, le=1e6)]  # mm
Count = Annotated[int, Field(ge=0, le=10**9)]
# a section of params or a descriptor's state as recorded: validated by its own class where it is used
JsonObject = Annotated[dict[str, JsonValue], Field(max_length=256)]


class _Record(BaseModel):
    """Unknown keys are errors, values immutable, numbers finite and never coerced."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class Ranges(_Record):
    """The pose ranges (mm, deg) the trials' start poses scale (a dataset's, or what an import's labels span)."""

    translation_mm: float = Field(ge=0, le=10_000)
    rotation_deg: float = Field(ge=0, le=180)


class DescriptorSettings(_Record):
    """The descriptor's settings the model was made with: ``descriptors.<key>`` of params."""

    key: Name
    values: JsonObject


class CameraReference(_Record):
    """A camera's reference: the descriptor's state there (JSON) and its values (D,)."""

    state: JsonObject
    values: list[Bounded] = Field(min_length=1, max_length=MAX_COLUMNS)


class Architecture(_Record):
    hidden: list[Annotated[int, Field(ge=1, le=4096)]] = Field(max_length=16)
    activation: Literal["tanh", "relu", "sigmoid", "sine"]
    outputs: Literal[6]


class Member(_Record):
    """One network of the ensemble: its seed, best epoch and error at the reference (mm, deg)."""

    seed: int = Field(ge=0, le=MAX_SEED + 64)  # the model's seed + k
    best_epoch: int = Field(ge=0, le=1_000_000)
    reference_bias: Axes6 | None = None


class Domain(_Record):
    """The inputs the networks were fitted on, and the test split's distance to them."""

    train_inputs: Count
    reference_captures: Count
    nearest_distance_q99: NonNegative


# The keys only a network's file has (with the descriptor's), and those only a peer's may have.
NETWORK_KEYS = (
    "source",
    "input_columns",
    "networks",
    "architecture",
    "members",
    "reference",
    "spread_captures",
    "spread_q99",
    "domain",
)
DESCRIPTOR_KEYS = ("descriptor", "descriptor_settings")
PEER_KEYS = ("points_mm", "windows", "residual_q99", "window_counts", "light_variants")


class ModelFile(_Record):
    """``data/models/<model>.json``: what a model is, what it was made from, what its law needs.

    A key a file leaves out stays out when it is dumped (a photometric peer has no
    descriptor); a key written as null stays null (an import has no simulated scene).
    """

    format: Format  # the schema version
    model: Name
    controller: Name  # pipeline.controllers.CONTROLLERS: neural for a network
    dataset: Name
    scene: Name | None  # None: an import of a real robot's recording
    scene_settings: JsonObject | None  # scenes.<scene> as acquired
    camera: CameraConfig
    cameras: list[CameraName] = Field(min_length=1, max_length=2)
    settings: JsonObject  # models.<model> or analytic_models.<model>
    rotation_center_mm: float = Field(ge=0, le=10_000)
    ranges: Ranges
    descriptor: Name | None = None
    descriptor_settings: DescriptorSettings | None = None
    # a network's (pipeline-mlp/2)
    source: Literal["image", "projection"] | None = None  # what the descriptor was computed from
    input_columns: list[Name] | None = Field(None, min_length=1, max_length=2 * MAX_COLUMNS)
    networks: int | None = Field(None, ge=1, le=64)
    architecture: Architecture | None = None
    members: list[Member] | None = Field(None, max_length=64)
    reference: dict[CameraName, CameraReference] | None = None
    reference_captures: Count | None = None
    spread_captures: Count | None = None
    spread_q99: Annotated[list[NonNegative], Field(min_length=6, max_length=6)] | None = None  # None: one network
    domain: Domain | None = None
    # a peer's (pipeline-controller/1)
    points_mm: list[Annotated[list[Coordinate], Field(min_length=3, max_length=3)]] | None = Field(
        None, max_length=1024
    )  # a point law's 3-D layout in the reference rig frame
    windows: dict[CameraName, CameraReference] | None = None  # IBVS on correlation windows
    residual_q99: NonNegative | None = None  # photometric: the residual at the reference under sensor noise
    window_counts: dict[CameraName, Count] | None = None  # robust windows: the windows kept per camera
    light_variants: Count | None = None  # robust windows: the reference under other lights they were chosen on

    @model_validator(mode="after")
    def _consistent(self) -> ModelFile:
        if len(set(self.cameras)) != len(self.cameras):
            raise _error("cameras", f"lists a camera twice: {self.cameras}")
        if self.format == MLP_FORMAT:
            _required(self, (*NETWORK_KEYS, "reference_captures", *DESCRIPTOR_KEYS), nullable=("spread_q99",))
            _absent(self, PEER_KEYS, "a network's")
            if self.controller != "neural":
                raise _error("controller", f"a {MLP_FORMAT} file is a network's, not {self.controller!r}'s")
        else:
            _absent(self, NETWORK_KEYS, "a peer controller's")
            if self.controller == "neural":
                raise _error("controller", f"a {CONTROLLER_FORMAT} file is a peer's, not a network's")
        if self.descriptor is not None or self.descriptor_settings is not None:
            _required(self, DESCRIPTOR_KEYS)
        if self.input_columns is not None and len(set(self.input_columns)) != len(self.input_columns):
            raise _error("input_columns", "a column is listed twice")
        if self.members is not None and len(self.members) != self.networks:
            raise _error("members", f"{len(self.members)} entries for {self.networks} networks")
        if self.reference is not None:
            missing = [c for c in self.cameras if c not in self.reference]
            if missing:
                raise _error("reference", f"no reference of camera {missing[0]}")
            other = [c for c in self.reference if c not in self.cameras]
            if other:
                raise _error("reference", f"camera {other[0]} is not one of cameras {self.cameras}")
        return self

    def json_bytes(self) -> bytes:
        """The file's bytes: every key it was made or read with, sorted, indented."""
        return json_bytes(self.model_dump(mode="json", exclude_unset=True))


def _required(file: ModelFile, keys: tuple[str, ...], nullable: tuple[str, ...] = ()) -> None:
    """Each of ``keys`` is in ``file``, and not null unless ``nullable``: else an error naming it."""
    for key in keys:
        if key not in file.model_fields_set:
            raise _error(key, None)
        if getattr(file, key) is None and key not in nullable:
            raise _error(key, f"null, where a {file.format} file has a value")


def _error(key: str, message: str | None) -> ValidationError:
    """A validation error at ``key``, as pydantic's own are (None: the key is missing)."""
    if message is None:
        line = InitErrorDetails(type="missing", loc=(key,), input=None)
    else:
        line = InitErrorDetails(type="value_error", loc=(key,), input=None, ctx={"error": message})
    return ValidationError.from_exception_data("ModelFile", [line])


def _absent(file: ModelFile, keys: tuple[str, ...], whose: str) -> None:
    for key in keys:
        if key in file.model_fields_set:
            raise _error(key, f"not a key of {whose} model file ({file.format})")


def read_model_file(path: Path, rerun: str, formats: tuple[Format, ...] = FORMATS) -> ModelFile:
    """The model file at ``path``, validated; ``rerun``: what writes it again."""
    data: Any = read_json(path, rerun, ModelError)
    if data.get("format") not in formats:
        want = " or ".join(repr(f) for f in formats)
        raise ModelError(f"{path}: format {data.get('format')!r}, expected {want}; {rerun}")
    return validated(ModelFile, data, path, rerun, ModelError)
