"""The five design variables of the semi-regular Gough-Stewart platform (paper, Sec. III.A)."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence

import numpy as np

from .arguments import did_you_mean

#: Order of the design vector everywhere in the toolbox: base long/short side, platform
#: long/short side, neutral height. All are lengths in one (any) unit.
DESIGN_NAMES: tuple[str, ...] = ("a1", "a2", "b1", "b2", "zp")


def hexagon_radius_squared(long_side, short_side):
    """Squared circumradius (a^2 + a b + b^2) / 3 of the semi-regular hexagon with sides (long a,
    short b), unit squared; plain arithmetic, so floats, numpy arrays and CasADi symbols alike."""
    return (long_side**2 + long_side * short_side + short_side**2) / 3.0


def hexagon_radius_squared_gradient(long_side, short_side):
    """(d/da, d/db) of hexagon_radius_squared: ((2 a + b) / 3, (a + 2 b) / 3), unit."""
    return (2 * long_side + short_side) / 3.0, (long_side + 2 * short_side) / 3.0


def hexagon_radius(long_side: float, short_side: float) -> float:
    """Circumradius of the semi-regular hexagon with sides (long, short), same unit (floats)."""
    return math.sqrt(hexagon_radius_squared(long_side, short_side))


def design_vector(design: Mapping[str, float] | Sequence[float]) -> np.ndarray:
    """Design as a float array (5,) in DESIGN_NAMES order, from a mapping or a sequence."""
    if isinstance(design, Mapping):
        # unknown keys first: a misspelt name is also a missing one, and the spelling is the news
        extra = sorted(set(design) - set(DESIGN_NAMES), key=str)
        if extra:
            raise ValueError(
                f"design has unknown key {extra[0]!r}{did_you_mean(extra[0], DESIGN_NAMES)}; "
                f"expected {', '.join(DESIGN_NAMES)}"
            )
        missing = [name for name in DESIGN_NAMES if name not in design]
        if missing:
            raise ValueError(f"design lacks {', '.join(missing)}; expected all of {', '.join(DESIGN_NAMES)}")
        values = [design[name] for name in DESIGN_NAMES]
    elif isinstance(design, (str, bytes)) or not isinstance(design, (Sequence, np.ndarray)):
        raise ValueError(
            f"design must be a sequence of {len(DESIGN_NAMES)} numbers or a mapping, got {type(design).__name__}"
        )
    else:
        values = list(design)
        if len(values) != len(DESIGN_NAMES):
            raise ValueError(f"design needs {len(DESIGN_NAMES)} values ({', '.join(DESIGN_NAMES)}), got {len(values)}")
    try:
        vector = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"design values must be numbers, got {str(values)[:200]}") from None
    if vector.shape != (len(DESIGN_NAMES),):
        raise ValueError(f"design values must be numbers, got {str(values)[:200]}")
    if not np.all(np.isfinite(vector)):
        raise ValueError(f"design values must be finite numbers, got {values}")
    return vector


def design_dict(vector: Sequence[float]) -> dict[str, float]:
    """Design array (5,) back to a {name: value} dict of plain floats."""
    return {name: float(value) for name, value in zip(DESIGN_NAMES, vector, strict=True)}


#: Largest |length| a design or a pose may hold (design units), as in a run config: far beyond
#: any platform in any unit, and far from where squared lengths overflow (1e300 gave NaN legs).
MAX_LENGTH = 1e12

#: A decimal number as a user writes it: float() alone also reads '1_7' as 17, 'inf' and 'nan'.
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def parse_number(text: str, what: str, limit: float) -> float:
    """A decimal number within [-limit, limit] from `text`; ValueError naming `what` otherwise."""
    text = text.strip()
    if not _NUMBER.fullmatch(text):
        raise ValueError(f"{what} must be a decimal number (like 1.5 or 2e-3), got '{text[:50]}'")
    value = float(text)
    if abs(value) > limit:
        raise ValueError(f"{what} must be within +-{limit:g}, got {text}")
    return value


def parse_design(text: str) -> dict[str, float]:
    """Parse 'a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732' into a design dict (each value within
    +-MAX_LENGTH, each name once)."""
    design: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise ValueError(f"design item '{item}' is not of the form name=value")
        if name not in DESIGN_NAMES:
            raise ValueError(
                f"unknown design variable '{name}'{did_you_mean(name, DESIGN_NAMES)}; "
                f"expected {', '.join(DESIGN_NAMES)}"
            )
        if name in design:
            raise ValueError(f"design variable '{name}' is given twice")
        design[name] = parse_number(value, f"design variable '{name}'", MAX_LENGTH)
    return design_dict(design_vector(design))
