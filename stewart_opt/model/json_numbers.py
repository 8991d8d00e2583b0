"""Numbers JSON has no literal for (inf, -inf, nan), written one way in every file and output: the
value is null in its place, and the record's top-level "non_finite" mapping names its path and
kind, {"worst.cond": "inf", "legs[1]": "nan", "physics.force[0][2]": "-inf"}. A file stays strict
JSON (RFC 8259: `json.loads(..., parse_constant=...)` meets no NaN or Infinity) and loses nothing;
a reader that does not care sees a null, as in records written before the list was kept.
"""

from __future__ import annotations

import json
import math

import numpy as np

#: The top-level key of a record that names its non-finite numbers (path -> "inf", "-inf" or "nan").
NON_FINITE = "non_finite"


def _kind(value: float) -> str:
    """The kind of a non-finite float: "nan", "inf" or "-inf"."""
    return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")


def _joined(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def strict(record: dict) -> dict:
    """`record` (nested dicts, lists, tuples, numpy arrays and scalars) as plain JSON values, each
    non-finite number null and named under NON_FINITE (path: kind), that key only when one is.

    A NON_FINITE mapping met inside (a part made strict on its own, then nested or merged) is
    folded into the top-level one under its path, so strict(strict(r)) == strict(r)."""
    names: dict[str, str] = {}

    def clean(value, path: str):
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, float):
            if math.isfinite(value):
                return float(value)
            names[path] = _kind(value)
            return None
        if isinstance(value, dict):
            out = {}
            for key, item in value.items():
                if key == NON_FINITE and isinstance(item, dict):
                    names.update({_joined(path, str(inner)): text for inner, text in item.items()})
                else:
                    out[key] = clean(item, _joined(path, str(key)))
            return out
        if isinstance(value, (list, tuple)):
            return [clean(item, f"{path}[{index}]") for index, item in enumerate(value)]
        return value

    cleaned = clean(record, "")
    if names:
        cleaned[NON_FINITE] = names
    return cleaned


def strict_json(record: dict, indent: int | None = 1) -> str:
    """JSON text of strict(record); json.dumps refuses any NaN or Infinity left (there is none)."""
    return json.dumps(strict(record), indent=indent, allow_nan=False)
