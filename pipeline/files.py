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
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, TypeVar

from pydantic import BaseModel, ValidationError

from pipeline.errors import PipelineError

M = TypeVar("M", bound=BaseModel)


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
    path: Path | str, rerun: str | None = None, error: type[PipelineError] = PipelineError
) -> Iterator[None]:
    """Name ``path`` in whatever goes wrong while its content is taken apart in the block."""
    try:
        yield
    except PipelineError:
        raise
    except KeyError as err:
        raise error(f"{path}: missing key {err.args[0]!r}{_hint(rerun)}") from None
    except (IndexError, TypeError, ValueError) as err:
        raise error(f"{path}: unexpected content ({type(err).__name__}: {err}){_hint(rerun)}") from None
