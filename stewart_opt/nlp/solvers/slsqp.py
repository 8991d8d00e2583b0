"""scipy's SLSQP on a CasADi NLP, called like an nlpsol Function.

The workspace NLPs have 5-7 variables and tens of rows: IPOPT's own work per iteration (its
barrier and KKT system, about 0.5 ms) outweighs the problem's numbers there, while a dense SQP
step on a problem this small costs a few microseconds. This wraps the same NLP dict {x, f, g,
p} for SLSQP with exact first derivatives from CasADi (the objective's gradient and the rows'
Jacobian, the extreme-eigenvalue rows' from their Callback), so the rows, bounds and gauge are
the ones IPOPT solves. No Hessian is formed: SLSQP keeps its own quasi-Newton one.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

#: The status of a solve SLSQP reports converged (scipy's exit mode 0).
SUCCEEDED = "SLSQP_Succeeded"
#: SLSQP's options unless a caller overrides them: ftol is its tolerance on the change of f
#: between iterations (f is the epigraph value, about 1 here); maxiter its iteration limit.
DEFAULT_SLSQP = {"ftol": 1e-10, "maxiter": 300}
MISSING = "the SLSQP workspace solver needs scipy (a dependency of stewart_opt): pip install scipy"


def status_name(mode: int, message: str) -> str:
    """SUCCEEDED for scipy's exit mode 0, else 'SLSQP_Failed' with the mode and scipy's message."""
    return SUCCEEDED if mode == 0 else f"SLSQP_Failed_{mode}: {message}"


class SlsqpSolver:
    """SLSQP on one NLP dict {x, f, g, p} (MX or SX); call it as an nlpsol Function:
    solver(x0=, lbx=, ubx=, lbg=, ubg=, p=) -> {"x": DM, "f": DM}; `stats()` as nlpsol's
    (return_status, iter_count, n_call_nlp_*, t_wall_nlp_*). Rows with lbg == ubg are
    equalities, the others one inequality per finite side."""

    def __init__(self, nlp: dict, options: dict | None = None, name: str = "slsqp"):
        try:
            from scipy.optimize import minimize
        except ImportError as error:
            raise ModuleNotFoundError(MISSING, name="scipy") from error
        self._minimize = minimize
        x, p, f, g = nlp["x"], nlp.get("p", ca.MX.sym("p", 0)), nlp["f"], nlp.get("g", ca.MX(0, 1))
        self.objective = ca.Function(f"{name}_f", [x, p], [f, ca.gradient(f, x)])
        self.rows = ca.Function(f"{name}_g", [x, p], [g, ca.densify(ca.jacobian(g, x))])
        self.options = DEFAULT_SLSQP | dict(options or {})
        self._stats: dict = {}

    def stats(self) -> dict:
        return dict(self._stats)

    def __call__(self, x0, lbx, ubx, lbg, ubg, p=()) -> dict:
        p = np.asarray(p, dtype=float).ravel()
        lbx, ubx = np.asarray(lbx, dtype=float).ravel(), np.asarray(ubx, dtype=float).ravel()
        lbg, ubg = np.asarray(lbg, dtype=float).ravel(), np.asarray(ubg, dtype=float).ravel()
        equal = np.flatnonzero(lbg == ubg)
        above = np.flatnonzero(np.isfinite(lbg) & (lbg != ubg))
        below = np.flatnonzero(np.isfinite(ubg) & (lbg != ubg))
        counts = {"f": 0, "g": 0}
        times = {"f": 0.0, "g": 0.0}
        last: dict = {}

        def rows(x):
            # one CasADi call gives the rows and their Jacobian; SLSQP asks for the Jacobian only at
            # the points it steps to, each one it evaluated last, so the call there serves both
            key = x.tobytes()
            if last.get("key") != key:
                began = time.perf_counter()
                values, jacobian = self.rows(x, p)
                last.update(key=key, g=np.asarray(values).ravel(), J=np.asarray(jacobian))
                counts["g"] += 1
                times["g"] += time.perf_counter() - began
            return last["g"], last["J"]

        def objective(x):
            began = time.perf_counter()
            value, gradient = self.objective(x, p)
            counts["f"] += 1
            times["f"] += time.perf_counter() - began
            return float(value), np.asarray(gradient).ravel()

        constraints = []
        if equal.size:
            constraints.append(
                {"type": "eq", "fun": lambda x: rows(x)[0][equal] - lbg[equal], "jac": lambda x: rows(x)[1][equal]}
            )
        if above.size or below.size:
            constraints.append(
                {
                    "type": "ineq",
                    "fun": lambda x: np.concatenate([rows(x)[0][above] - lbg[above], ubg[below] - rows(x)[0][below]]),
                    "jac": lambda x: np.vstack([rows(x)[1][above], -rows(x)[1][below]]),
                }
            )
        bounds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None) for lo, hi in zip(lbx, ubx)]
        start = np.clip(np.asarray(x0, dtype=float).ravel(), lbx, ubx)
        began = time.perf_counter()
        with np.errstate(all="ignore"):
            result = self._minimize(
                objective, start, jac=True, method="SLSQP", bounds=bounds, constraints=constraints,
                options={"ftol": self.options["ftol"], "maxiter": int(self.options["maxiter"])},
            )  # fmt: skip
        x = np.clip(np.asarray(result.x, dtype=float), lbx, ubx)
        finite = np.all(np.isfinite(x)) and np.isfinite(result.fun)
        status = status_name(int(result.status), str(result.message)) if finite else "SLSQP_Failed: not finite"
        self._stats = {
            "return_status": status,
            "success": status == SUCCEEDED,
            "iter_count": int(result.nit),
            "n_call_nlp_f": counts["f"],
            "n_call_nlp_grad_f": counts["f"],
            "n_call_nlp_g": counts["g"],
            "n_call_nlp_jac_g": counts["g"],
            "t_wall_nlp_f": times["f"],
            "t_wall_nlp_g": times["g"],
            "t_wall_total": time.perf_counter() - began,
        }
        return {"x": ca.DM(x), "f": ca.DM(float(result.fun))}
