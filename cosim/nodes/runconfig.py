"""A RunConfig as JSON and back, so that every node process runs the very configuration the master resolved."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import types
import typing
from pathlib import Path
from typing import Any

from cosim.config import RunConfig
from cosim.errors import UserError


def to_json(config: RunConfig) -> str:
    return json.dumps(config.to_dict(), sort_keys=True)


def digest(config: RunConfig) -> str:
    """A short fingerprint of the configuration: nodes report it, the master compares it with its own."""
    return hashlib.sha256(to_json(config).encode()).hexdigest()[:16]


def _value(hint: Any, value: Any) -> Any:
    if dataclasses.is_dataclass(hint):
        return _build(hint, value)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        for arm in typing.get_args(hint):
            if value is not None and (dataclasses.is_dataclass(arm) or typing.get_origin(arm) is tuple):
                return _value(arm, value)
        return value
    if origin is tuple and isinstance(value, list):  # JSON has no tuples; anything else is left to the check
        return tuple(value)
    return value


def _build(cls: type, data: dict[str, Any]) -> Any:
    from world import WorldConfig  # RunConfig names it only for type checkers

    if not isinstance(data, dict):
        raise UserError(f"run configuration: {cls.__name__} must be a JSON object (got {data!r})")
    hints = typing.get_type_hints(cls, localns={"WorldConfig": WorldConfig})
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise UserError(f"run configuration: unknown field(s) {', '.join(unknown)} of {cls.__name__}")
    return cls(**{name: _value(hints[name], value) for name, value in data.items()})


def from_json(text: str) -> RunConfig:
    try:
        data = json.loads(text)
    except ValueError as err:
        raise UserError(f"run configuration is not valid JSON ({err})") from None
    if not isinstance(data, dict):
        raise UserError("run configuration must be a JSON object")
    return _build(RunConfig, data)


def load(path: Path) -> RunConfig:
    try:
        return from_json(Path(path).read_text())
    except OSError as err:
        raise UserError(f"--config {path}: {err.strerror}") from None
    except UnicodeDecodeError:
        raise UserError(f"--config {path} must be a JSON text file (got bytes that are not UTF-8)") from None
