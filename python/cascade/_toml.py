"""Python objects as a scene's TOML text: the tables of docs/scene-format.md, under the same names."""

import json
import math
import os
import re
from typing import Any, Mapping

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: Any, where: str) -> str:
    if not isinstance(k, str):
        raise TypeError(f"{where}: keys must be strings, got {k!r}")
    return k if _BARE_KEY.match(k) else _string(k)


def _string(s: str) -> str:
    # JSON's escapes are TOML's; DEL must be escaped in TOML as well.
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _value(v: Any, where: str) -> str:
    """One value written inline (numbers exactly: repr gives the shortest text that reads back the same double)."""
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):  # NumPy scalars and arrays
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return float.__repr__(v)
    if isinstance(v, (str, os.PathLike)):
        return _string(os.fspath(v))
    if isinstance(v, Mapping):
        items = [f"{_key(k, where)} = {_value(x, f'{where}.{k}')}" for k, x in v.items() if x is not None]
        return "{" + ", ".join(items) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    raise TypeError(f"{where}: {type(v).__name__} is not a scene value (numbers, strings, booleans, lists, dicts)")


def dumps(tables: Mapping[str, Any]) -> str:
    """The TOML text of a scene given as {table: dict, array_of_tables: [dict, ...], key: value}.

    A dict becomes a [table], a list of dicts an [[array of tables]], anything nested an inline
    value; a None value is left out (the key's default applies).
    """
    head, body = [], []
    for name, value in tables.items():
        if value is None:
            continue
        key = _key(name, "scene")
        if hasattr(value, "tolist"):
            value = value.tolist()
        if isinstance(value, Mapping):
            body.append(f"[{key}]")
            body.extend(f"{_key(k, name)} = {_value(v, f'{name}.{k}')}" for k, v in value.items() if v is not None)
            body.append("")
        elif isinstance(value, (list, tuple)) and value and all(isinstance(t, Mapping) for t in value):
            for i, t in enumerate(value):
                body.append(f"[[{key}]]")
                body.extend(f"{_key(k, name)} = {_value(v, f'{name}[{i}].{k}')}" for k, v in t.items() if v is not None)
                body.append("")
        else:
            head.append(f"{key} = {_value(value, name)}")
    return "\n".join(head + ([""] if head else []) + body)
