"""Scenario keys from Python: keyword arguments and dicts, flattened to dotted keys."""

import json
import math

__all__ = ["overrides_json"]


def _flatten(prefix, value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str):
                raise ValueError(f"scenario key {prefix}{k!r}: keys are strings")
            _flatten(f"{prefix}{k}.", v, out)
    else:
        out[prefix[:-1]] = value


def _plain(key, value):
    """A value JSON can carry exactly (numpy scalars and arrays become Python numbers)."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(key, v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"scenario key `{key}` = {value}: expected a finite number")
    if value is None:
        raise ValueError(f"scenario key `{key}`: None is not a value")
    if not isinstance(value, (bool, int, float, str)):
        raise ValueError(
            f"scenario key `{key}` = {value!r}: expected a number, bool, string or list"
        )
    return value


def overrides_json(scenario=None, keys=None):
    """The JSON text of dotted scenario keys from a dict (nested or dotted) and keyword
    arguments (a double underscore stands for a dot: ``initial__theta=0.2``)."""
    flat = {}
    if scenario is not None:
        if not isinstance(scenario, dict):
            raise ValueError(f"scenario: expected a dict of keys, got {type(scenario).__name__}")
        _flatten("", scenario, flat)
    for k, v in (keys or {}).items():
        _flatten(k.replace("__", ".") + ".", v, flat)
    return json.dumps({k: _plain(k, v) for k, v in flat.items()}, allow_nan=False)
