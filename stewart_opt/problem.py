"""Problem builder: one NLP per cost function over the free design variables, at the neutral pose.

Builds, never solves. The NLP uses CasADi's names: x = [free design variables; slacks],
p = [values of all five design variables (only the fixed ones are read); gauge value],
g = [cost constraints (= 0); gauge constraint (= 0)].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .costs import Cost, SymbolicBlock, get_cost
from .design import DESIGN_NAMES, hexagon_radius
from .model import neutral_jacobian
from .symmetry import block_parts, spectral_blocks
from .three_points import ThreePoints

GAUGES = ("platform_radius", "base_radius", "none")


@dataclass(frozen=True)
class Variable:
    """Bounds of one design variable (unit of length); lower == upper fixes it."""

    lower: float = 0.0
    upper: float = np.inf

    def __post_init__(self):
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
            raise ValueError(f"unknown gauge '{self.kind}'; valid gauges: {', '.join(GAUGES)}")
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
    #: design (5,) -> the blocks of X at the neutral pose (re, then im for complex blocks)
    block_function: ca.Function = field(repr=False)
    block_real: tuple[bool, ...] = ()
    initial_slack: object = field(default=None, repr=False)

    @property
    def n_design(self) -> int:
        return len(self.free)

    def full_design(self, x: np.ndarray) -> np.ndarray:
        """All five design values (5,) from an NLP point x (the fixed ones from p)."""
        design = self.p[:5].copy()
        design[[DESIGN_NAMES.index(n) for n in self.free]] = np.asarray(x).ravel()[: self.n_design]
        return design

    def numeric_blocks(self, design: np.ndarray) -> list[np.ndarray]:
        """The blocks of X = M^T M at `design` (5,), as real or complex Hermitian arrays."""
        parts = iter(self.block_function.call([design]))
        return [np.array(next(parts)) if real else np.array(next(parts)) + 1j * np.array(next(parts))
                for real in self.block_real]

    def gauged_start(self, start) -> np.ndarray:
        """A full design start (5,) with the fixed values set, scaled into the gauge (same M)
        and clipped to the bounds."""
        design = np.array(start, dtype=float)
        fixed = [i for i, name in enumerate(DESIGN_NAMES) if self.variables[name].fixed]
        design[fixed] = self.p[fixed]
        design = self.gauge.into_gauge(design)
        free_index = [DESIGN_NAMES.index(n) for n in self.free]
        design[free_index] = np.clip(design[free_index], self.lbx[: self.n_design], self.ubx[: self.n_design])
        return design

    def initial_point(self, design: np.ndarray) -> np.ndarray:
        """NLP start x0 at a full design (5,): its free values, then slacks from the blocks of X."""
        free_index = [DESIGN_NAMES.index(n) for n in self.free]
        return np.concatenate([design[free_index], self.initial_slack(self.numeric_blocks(design))])


def _symbolic_blocks(design, three_points: ThreePoints):
    """Blocks of X = M^T M at the neutral pose of `design` (SX): SymbolicBlocks and flat outputs."""
    X = neutral_jacobian(design, three_points)
    X = X.T @ X
    symbolic, outputs = [], []
    for block in spectral_blocks(three_points):
        re, im = block_parts(X, block)
        symbolic.append(SymbolicBlock(re, im, block.multiplicity))
        outputs += [re] if im is None else [re, im]
    return symbolic, outputs


def _design_expression(free: list[str], p_design):
    symbols = {name: ca.SX.sym(name) for name in free}
    design = ca.vertcat(*[symbols[name] if name in symbols else p_design[i] for i, name in enumerate(DESIGN_NAMES)])
    return design, ca.vertcat(*[symbols[name] for name in free])


def build_problem(
    cost_name: str,
    variables: dict[str, Variable] | None = None,
    three_points: ThreePoints = ThreePoints(),
    gauge: Gauge = Gauge(),
    psd_method: str | None = None,
) -> DesignProblem:
    """The NLP of `cost_name` over the free variables (bounds per Variable; default [0, inf)).

    With a gauge other than 'none', no variable may be fixed at a non-zero value (that already
    fixes the scale) and the gauged sides must stay free. Raises ValueError with the reason.
    """
    cost = get_cost(cost_name)
    variables = {name: Variable() for name in DESIGN_NAMES} | dict(variables or {})
    unknown = sorted(set(variables) - set(DESIGN_NAMES))
    if unknown:
        raise ValueError(f"unknown design variables {', '.join(unknown)}; valid: {', '.join(DESIGN_NAMES)}")
    free = [name for name in DESIGN_NAMES if not variables[name].fixed]
    if not free:
        raise ValueError("all design variables are fixed: nothing to optimise")
    scale_fixers = [name for name in DESIGN_NAMES if variables[name].fixed and variables[name].lower > 0]
    if gauge.kind != "none" and scale_fixers:
        raise ValueError(
            f"gauge {gauge.kind} conflicts with fixed non-zero {', '.join(scale_fixers)} (the scale is already "
            "fixed): use gauge: none"
        )

    p_design = ca.SX.sym("design_values", 5)
    p_gauge = ca.SX.sym("gauge_value")
    design, x_design = _design_expression(free, p_design)
    symbolic, _ = _symbolic_blocks(design, three_points)
    formulation = cost.formulate(symbolic) if psd_method is None else cost.formulate(symbolic, psd_method)

    constraints = [formulation.constraints]
    if gauge.kind != "none":
        long, short = (design[2], design[3]) if gauge.kind == "platform_radius" else (design[0], design[1])
        # squared circumradius, polynomial, so the gauge is a smooth equality
        constraints.append((long**2 + long * short + short**2) / 3 - p_gauge**2)
    g = ca.vertcat(*constraints)

    nlp = {
        "x": ca.vertcat(x_design, formulation.slack),
        "f": formulation.objective,
        "g": g,
        "p": ca.vertcat(p_design, p_gauge),
    }
    lbx = np.concatenate([[variables[n].lower for n in free], formulation.slack_lower])
    ubx = np.concatenate([[variables[n].upper for n in free], formulation.slack_upper])
    p = np.array([variables[n].lower if variables[n].fixed else 0.0 for n in DESIGN_NAMES] + [gauge.value])
    full = ca.SX.sym("design", 5)
    _, outputs = _symbolic_blocks(full, three_points)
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
        block_function=ca.Function("X_blocks", [full], outputs),
        block_real=tuple(block.real for block in symbolic),
        initial_slack=formulation.initial_slack,
    )
