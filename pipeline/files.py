"""Reading the files one stage hands another: every problem names the file, and the key.

A stage reads what an earlier one wrote (a model's JSON, a feature table's reference state,
evaluate's metrics). Such a file can still be wrong: truncated, edited by hand, left over from
an older version. Each reader here turns what can go wrong into one
:class:`~pipeline.errors.PipelineError` naming the file and the key, with the command that
writes the file again (``rerun``):

- :func:`read_json`: missing, unreadable, not JSON, not an object, or holding a number JSON
  cannot hold (``NaN``, ``Infinity``: the pipeline writes none, :func:`pipeline.io.json_bytes`);
- :func:`validated`: a pydantic schema of what the reader relies on (extra keys allowed), so a
  missing key, a wrong type or a value out of its bounds is named by its dotted key;
- :func:`interpreting`: any ``KeyError``, ``IndexError``, ``TypeError`` or ``ValueError``
  raised while code takes a file's content apart, for readers without a schema.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from pipeline.errors import PipelineError

M = TypeVar("M", bound=BaseModel)


def control_flow(err: BaseException) -> bool:
    """Whether ``err`` is Ctrl-C, an exit or a generator's close, which no reader may swallow.

    Readers catch ``BaseException`` and then re-raise these: a Rust library's panic (polars',
    safetensors', through pyo3: ``PanicException``) is a ``BaseException`` but no ``Exception``,
    and a file can provoke one.
    """
    return isinstance(err, (KeyboardInterrupt, SystemExit, GeneratorExit))


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a JSON number")


def _hint(rerun: str | None) -> str:
    return f"; {rerun}" if rerun else ""


def read_json(path: Path | str, rerun: str | None = None, error: type[PipelineError] = PipelineError) -> dict:
    """The JSON object in ``path``; ``rerun``: what writes it again (``run train first``)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{path}: not found{_hint(rerun)}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise error(f"{path}: cannot be read ({type(err).__name__}: {err}){_hint(rerun)}") from None
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except (ValueError, RecursionError) as err:
        raise error(f"{path}: not valid JSON ({' '.join(str(err).split())}){_hint(rerun)}") from None
    if not isinstance(data, dict):
        raise error(f"{path}: expected a JSON object, got {type(data).__name__}{_hint(rerun)}")
    return data


def validation_message(err: ValidationError, limit: int = 3) -> str:
    """A pydantic error on one line: each problem's dotted key and message (the first ``limit``)."""
    parts = []
    for e in err.errors()[:limit]:
        key = ".".join(str(p) for p in e["loc"]) or "<top level>"
        msg = "required key is missing" if e["type"] == "missing" else e["msg"].removeprefix("Value error, ")
        if "input" in e and e["type"] not in ("missing", "value_error") and not isinstance(e["input"], (dict, list)):
            msg += f" (got {e['input']!r})"
        parts.append(f"{key}: {msg}")
    more = len(err.errors()) - limit
    return "; ".join(parts) + (f" (and {more} more)" if more > 0 else "")


def validated(
    schema: type[M], data: Any, path: Path | str, rerun: str | None = None, error: type[PipelineError] = PipelineError
) -> M:
    """``data`` (a file's content) checked against ``schema``; problems name ``path`` and the key."""
    try:
        return schema.model_validate(data)
    except ValidationError as err:
        raise error(f"{path}: {validation_message(err)}{_hint(rerun)}") from None


@contextmanager
def interpreting(
    path: Path | str,
    rerun: str | None = None,
    error: type[PipelineError] = PipelineError,
    also: tuple[type[Exception], ...] = (),
) -> Iterator[None]:
    """Name ``path`` in whatever goes wrong while its content is taken apart in the block
    (``also``: a reading library's own errors, e.g. polars')."""
    unexpected: tuple[type[Exception], ...] = (IndexError, TypeError, ValueError, *also)
    try:
        yield
    except PipelineError:
        raise
    except KeyError as err:
        raise error(f"{path}: missing key {err.args[0]!r}{_hint(rerun)}") from None
    except unexpected as err:
        text = " ".join(str(err).split())[:300]
        raise error(f"{path}: unexpected content ({type(err).__name__}: {text}){_hint(rerun)}") from None


class Named(dict):
    """A JSON object read from ``path`` whose missing keys are named: ``m["ratios"]["1"]``
    raises a PipelineError ``<path>: missing key ratios.1`` (nested objects and lists too), for
    readers that take a file apart key by key (the report, the figures)."""

    def __init__(self, data: dict, path: Path | str, rerun: str | None = None, where: str = "") -> None:
        super().__init__(data)
        self._path, self._rerun, self._where = path, rerun, where

    def _wrap(self, key: Any, value: Any) -> Any:
        where = f"{self._where}.{key}" if self._where else str(key)
        if isinstance(value, dict):
            return Named(value, self._path, self._rerun, where)
        if isinstance(value, list):
            return NamedList(value, self._path, self._rerun, where)
        return value

    def __getitem__(self, key: Any) -> Any:
        try:
            value = super().__getitem__(key)
        except KeyError:
            where = f"{self._where}.{key}" if self._where else str(key)
            raise PipelineError(f"{self._path}: missing key {where}{_hint(self._rerun)}") from None
        return self._wrap(key, value)

    def get(self, key: Any, default: Any = None) -> Any:
        return self[key] if key in self else default  # noqa: SIM401 (this is get)

    def items(self):  # type: ignore[override]
        return [(k, self._wrap(k, v)) for k, v in super().items()]

    def values(self):  # type: ignore[override]
        return [self._wrap(k, v) for k, v in super().items()]


class NamedList(list):
    """A JSON array of a :class:`Named` object: its items' keys are named too."""

    def __init__(self, data: list, path: Path | str, rerun: str | None, where: str) -> None:
        super().__init__(data)
        self._path, self._rerun, self._where = path, rerun, where

    def _wrap(self, i: int, value: Any) -> Any:
        return Named._wrap(self, i, value)  # type: ignore[arg-type]

    def __getitem__(self, i: Any) -> Any:
        try:
            value = super().__getitem__(i)
        except IndexError:
            raise PipelineError(f"{self._path}: {self._where} has no item {i}{_hint(self._rerun)}") from None
        return value if isinstance(i, slice) else self._wrap(i, value)

    def __iter__(self):
        return (self._wrap(i, v) for i, v in enumerate(super().__iter__()))


MAX_YAML_DEPTH = 64  # nesting levels: params.yaml has 6
MAX_YAML_VALUES = 1_000_000  # values, counting each use of an alias: params.yaml has about 2 000


def check_tree(data: Any, path: Path | str, error: type[PipelineError] = PipelineError) -> None:
    """Refuse parsed YAML (or JSON) that is no plain tree: an alias that refers to itself (``a: &x [*x]``), aliases
    that expand to more than ``MAX_YAML_VALUES`` values (a "billion laughs"), or nesting beyond
    ``MAX_YAML_DEPTH``. Each names where it happens."""
    stack: list[tuple[Any, tuple[str, ...], frozenset[int]]] = [(data, (), frozenset())]
    count = 0
    while stack:
        node, where, above = stack.pop()
        count += 1
        key = ".".join(where) or "<top level>"
        if count > MAX_YAML_VALUES:
            raise error(f"{path}: its aliases expand to more than {MAX_YAML_VALUES:,} values (at {key})")
        if not isinstance(node, (dict, list)):
            continue
        if id(node) in above:
            raise error(f"{path}: {key}: a YAML alias that refers to itself (a value cannot contain itself)")
        if len(where) >= MAX_YAML_DEPTH:
            raise error(f"{path}: {key}: nested deeper than {MAX_YAML_DEPTH} levels")
        inner = above | {id(node)}
        items = node.items() if isinstance(node, dict) else enumerate(node)
        stack.extend((v, (*where, str(k)), inner) for k, v in items)
