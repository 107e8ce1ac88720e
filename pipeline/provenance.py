"""Settings a model was made with, against the settings in params: what differs, key by key."""

from __future__ import annotations

from typing import Any


def flatten(data: Any, prefix: str) -> dict[str, Any]:
    """``{"a.b": 1, "a.c.0": 2}`` for nested dicts and lists under ``prefix``."""
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k in sorted(data):
            out.update(flatten(data[k], f"{prefix}.{k}"))
        return out or {prefix: {}}
    if isinstance(data, (list, tuple)):
        out = {}
        for i, v in enumerate(data):
            out.update(flatten(v, f"{prefix}.{i}"))
        return out or {prefix: []}
    return {prefix: data}


def differences(recorded: Any, current: Any, prefix: str) -> list[str]:
    """``"<key> is <recorded> in the model, <current> in params"`` for every key that differs."""
    a, b = flatten(recorded, prefix), flatten(current, prefix)
    out = []
    for key in sorted(set(a) | set(b)):
        if a.get(key, "<absent>") != b.get(key, "<absent>"):
            out.append(f"{key} is {a.get(key, '<absent>')!r} in the model, {b.get(key, '<absent>')!r} in params")
    return out
