"""Problem builder: one NLP per cost function over the free design variables, at the neutral pose.

Builds, never solves. The NLP uses CasADi's names: x = [free design variables; slacks],
p = [values of all five design variables (only the fixed ones are read); gauge value],
g = [cost constraints; gauge constraint (= 0)].

The NLP works in lengths divided by a reference length (`DesignProblem.scale`: the gauge
value, or without a gauge the largest finite upper bound), so IPOPT sees the same numbers
whatever the user's unit; M does not change under that scaling, and J's L is scaled with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ...model.arguments import checked_length, checked_three_points, did_you_mean
from ...model.design import DESIGN_NAMES, hexagon_radius, hexagon_radius_squared
from ...model.functions import neutral_classical_jacobian, neutral_jacobian
from ...model.symmetry import block_parts, spectral_blocks, twist_blocks
from ...model.three_points import ThreePoints
from ..costs.neutral_costs import Cost, SymbolicBlock, get_cost

GAUGES = ("platform_radius", "base_radius", "none")
JACOBIANS = ("M", "J")
#: Default upper bound of every design variable (the config's default too).
DEFAULT_UPPER = 10.0


@dataclass(frozen=True)
class Variable:
    """Bounds of one design variable (unit of length); lower == upper fixes it."""

    lower: float = 0.0
    upper: float = DEFAULT_UPPER

    def __post_init__(self):
        for bound in (self.lower, self.upper):
            if isinstance(bound, bool) or not isinstance(bound, (int, float, np.floating, np.integer)):
                raise ValueError(f"bounds must be numbers, got {bound!r}"[:200])
            if math.isnan(bound):
                raise ValueError("bounds must not be NaN")
        if not self.lower >= 0.0:
            raise ValueError(f"lower bound must be >= 0 (Eq. 16), got {self.lower}")
        if not self.lower <= self.upper:
            raise ValueError(f"lower bound {self.lower} exceeds upper bound {self.upper}")

    @property
    def fixed(self) -> bool:
        return self.lower == self.upper


@dataclass(frozen=True)
class Gauge:
    """Fixes the free scale of a design: platform (or base) circumradius = value, or none."""

    kind: str = "platform_radius"
    value: float = 1.0

    def __post_init__(self):
        if self.kind not in GAUGES:
            raise ValueError(
                f"unknown gauge '{self.kind}'{did_you_mean(self.kind, GAUGES)}; valid gauges: {', '.join(GAUGES)}"
            )
        if self.kind != "none" and not self.value > 0:
            raise ValueError(f"gauge value must be > 0, got {self.value}")

    def radius(self, design: np.ndarray) -> float:
        """The gauged quantity of a design (5,); 1.0 for no gauge."""
        if self.kind == "platform_radius":
            return hexagon_radius(design[2], design[3])
        if self.kind == "base_radius":
            return hexagon_radius(design[0], design[1])
        return 1.0

    def into_gauge(self, design: np.ndarray) -> np.ndarray:
        """The same ray scaled into the gauge (M is unchanged by the scaling)."""
        radius = self.radius(design)
        return design * (self.value / radius) if self.kind != "none" and radius > 0 else design.copy()


@dataclass(frozen=True)
class DesignProblem:
    """One NLP of a cost function, with its bounds and names; solve with `solve.Solver`."""

    cost: Cost
    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    p: np.ndarray
    x_names: list[str]
    free: list[str]
    variables: dict[str, Variable]
    gauge: Gauge
    three_points: ThreePoints
    jacobian: str
    length: float | None
    #: reference length (user unit) that the NLP's lengths are divided by
    scale: float
    #: design (5,) -> the blocks of X at the neutral pose (re, then im for complex blocks)
    block_function: ca.Function = field(repr=False)
    block_real: tuple[bool, ...] = ()
    initial_slack: object = field(default=None, repr=False)

    @property
    def n_design(self) -> int:
        return len(self.free)

    def full_design(self, x: np.ndarray) -> np.ndarray:
        """All five design values (5,) in the user's unit from an NLP point x (fixed ones exact)."""
        design = np.array([self.variables[n].lower for n in DESIGN_NAMES])
        design[[DESIGN_NAMES.index(n) for n in self.free]] = np.asarray(x).ravel()[: self.n_design] * self.scale
        return design

    def numeric_blocks(self, design: np.ndarray) -> list[np.ndarray]:
        """The blocks of X = M^T M (or J^T J) at `design` (5,) in the user's unit, as real or complex arrays."""
        parts = iter(self.block_function.call([np.asarray(design, dtype=float) / self.scale]))
        return [
            np.array(next(parts)) if real else np.array(next(parts)) + 1j * np.array(next(parts))
            for real in self.block_real
        ]

    def gauged_start(self, start) -> np.ndarray:
        """A full design start (5,) with the fixed values set, scaled into the gauge (same M)
        and clipped to the bounds."""
        design = np.array(start, dtype=float)
        for i, name in enumerate(DESIGN_NAMES):
            variable = self.variables[name]
            design[i] = variable.lower if variable.fixed else design[i]
        design = self.gauge.into_gauge(design)
        for i, name in enumerate(DESIGN_NAMES):
            design[i] = min(max(design[i], self.variables[name].lower), self.variables[name].upper)
        return design

    def initial_point(self, design: np.ndarray) -> np.ndarray:
        """NLP start x0 at a full design (5,, user unit): its scaled free values, then the slacks."""
        free_index = [DESIGN_NAMES.index(n) for n in self.free]
        return np.concatenate([design[free_index] / self.scale, self.initial_slack(self.numeric_blocks(design))])


def checked_gauge(gauge) -> Gauge:
    """`gauge` itself when it is a Gauge; TypeError naming the fix otherwise (a bare name is
    not taken: its value would be a silent default)."""
    if isinstance(gauge, Gauge):
        return gauge
    example = f"Gauge({gauge!r})" if isinstance(gauge, str) else "Gauge('platform_radius', 1.0)"
    raise TypeError(f"gauge must be a Gauge (for example {example}), got {type(gauge).__name__} {str(gauge)[:60]}")


def _block_function(three_points: ThreePoints, jacobian: str, length: float | None):
    """Function design (5,) -> the blocks of X = M^T M (or J^T J) at the neutral pose (re, then
    im for complex blocks), and the blocks' (real, multiplicity)."""
    design = ca.SX.sym("design", 5)
    if jacobian == "J":
        matrix, blocks = neutral_classical_jacobian(design, length), twist_blocks()
    else:
        matrix, blocks = neutral_jacobian(design, three_points), spectral_blocks(three_points)
    outputs = []
    for block in blocks:
        re, im = block_parts(matrix, block)
        outputs += [re] if im is None else [re, im]
    return ca.Function("X_blocks", [design], outputs), [(block.real, block.multiplicity) for block in blocks]


def _symbolic_blocks(block_function: ca.Function, structure, design) -> list[SymbolicBlock]:
    """The blocks as SX expressions of `design` (calling an SX Function on SX inlines it)."""
    parts = iter(block_function.call([design]))
    return [SymbolicBlock(next(parts), None if real else next(parts), multiplicity) for real, multiplicity in structure]


def reference_length(variables: dict[str, Variable], free: list[str], gauge: Gauge) -> float:
    """The length the NLP divides all lengths by: the gauge value, else the largest finite upper
    bound of a free variable, else 1. It follows the user's unit, so the NLP does not."""
    if gauge.kind != "none":
        return gauge.value
    finite = [variables[n].upper for n in free if np.isfinite(variables[n].upper) and variables[n].upper > 0]
    return max(finite) if finite else 1.0


def design_expression(free: list[str], p_design):
    symbols = {name: ca.SX.sym(name) for name in free}
    design = ca.vertcat(*[symbols[name] if name in symbols else p_design[i] for i, name in enumerate(DESIGN_NAMES)])
    return design, ca.vertcat(*[symbols[name] for name in free])


def resolve_variables(variables: dict[str, Variable] | None, gauge: Gauge) -> tuple[dict[str, Variable], list[str]]:
    """All five variables (unnamed ones [0, 10]) and the names of the free ones; ValueError for a
    bad name or type, nothing free, or a gauge that conflicts with a fixed non-zero length."""
    variables = {name: Variable() for name in DESIGN_NAMES} | dict(variables or {})
    unknown = sorted(set(variables) - set(DESIGN_NAMES))
    if unknown:
        raise ValueError(
            f"unknown design variable {unknown[0]!r}{did_you_mean(unknown[0], DESIGN_NAMES)}; valid: "
            f"{', '.join(DESIGN_NAMES)}"
        )
    wrong = sorted(name for name, v in variables.items() if not isinstance(v, Variable))
    if wrong:
        raise ValueError(f"variables {', '.join(wrong)} must be Variable(lower, upper) (lower == upper fixes one)")
    free = [name for name in DESIGN_NAMES if not variables[name].fixed]
    if not free:
        raise ValueError("all design variables are fixed: nothing to optimise")
    scale_fixers = [name for name in DESIGN_NAMES if variables[name].fixed and variables[name].lower > 0]
    if gauge.kind != "none" and scale_fixers:
        raise ValueError(
            f"gauge {gauge.kind} conflicts with fixed non-zero {', '.join(scale_fixers)} (the scale is already "
            "fixed): use gauge: none"
        )
    return variables, free


def build_problem(
    cost_name: str,
    variables: dict[str, Variable] | None = None,
    three_points: ThreePoints = ThreePoints(),
    gauge: Gauge = Gauge(),
    psd_method: str | None = None,
    jacobian: str = "M",
    length: float | None = None,
) -> DesignProblem:
    """The NLP of `cost_name` over the free variables (bounds per Variable; default [0, inf)).

    three_points: where the points T lie (a ThreePoints); gauge: a Gauge; jacobian: "M" or "J";
    length: J's characteristic length L (> 0, default the platform circumradius). With a gauge
    other than 'none', no variable may be fixed at a non-zero value (that already fixes the
    scale) and the gauged sides must stay free. Raises ValueError with the reason, TypeError
    for a gauge or three_points of the wrong type.
    """
    three_points, gauge = checked_three_points(three_points), checked_gauge(gauge)
    length = checked_length(length)
    cost = get_cost(cost_name)
    if jacobian not in JACOBIANS:
        raise ValueError(
            f"unknown jacobian {jacobian!r}{did_you_mean(str(jacobian), JACOBIANS)}; valid: {', '.join(JACOBIANS)}"
        )
    if jacobian == "J" and length is not None and gauge.kind != "none":
        raise ValueError("a fixed characteristic length L fixes the scale of J: use gauge none")
    variables, free = resolve_variables(variables, gauge)

    scale = reference_length(variables, free, gauge)
    scaled_length = None if length is None else length / scale
    p_design = ca.SX.sym("design_values", 5)
    p_gauge = ca.SX.sym("gauge_value")
    design, x_design = design_expression(free, p_design)
    block_function, structure = _block_function(three_points, jacobian, scaled_length)
    symbolic = _symbolic_blocks(block_function, structure, design)
    formulation = cost.formulate(symbolic) if psd_method is None else cost.formulate(symbolic, psd_method)

    constraints = [formulation.constraints]
    if gauge.kind != "none":
        long, short = (design[2], design[3]) if gauge.kind == "platform_radius" else (design[0], design[1])
        # squared circumradius, polynomial, so the gauge is a smooth equality
        constraints.append(hexagon_radius_squared(long, short) - p_gauge**2)
    g = ca.vertcat(*constraints)

    nlp = {
        "x": ca.vertcat(x_design, formulation.slack),
        # common subexpressions shared once: fewer operations in every derivative IPOPT asks for
        "f": ca.cse(formulation.objective),
        "g": ca.cse(g),
        "p": ca.vertcat(p_design, p_gauge),
    }
    lbx = np.concatenate([[variables[n].lower / scale for n in free], formulation.slack_lower])
    ubx = np.concatenate([[variables[n].upper / scale for n in free], formulation.slack_upper])
    fixed_values = [variables[n].lower / scale if variables[n].fixed else 0.0 for n in DESIGN_NAMES]
    p = np.array(fixed_values + [gauge.value / scale])
    return DesignProblem(
        cost=cost,
        nlp=nlp,
        lbx=lbx,
        ubx=ubx,
        lbg=np.concatenate([formulation.lbg, np.zeros(g.numel() - formulation.lbg.size)]),
        ubg=np.concatenate([formulation.ubg, np.zeros(g.numel() - formulation.ubg.size)]),
        p=p,
        x_names=free + [f"slack{i}" for i in range(formulation.slack.numel())],
        free=free,
        variables=variables,
        gauge=gauge,
        three_points=three_points,
        jacobian=jacobian,
        length=length,
        scale=scale,
        block_function=block_function,
        block_real=tuple(real for real, _ in structure),
        initial_slack=formulation.initial_slack,
    )
