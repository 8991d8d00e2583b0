"""IPOPT options: the toolbox defaults and a check that IPOPT accepts user options."""

from __future__ import annotations

import contextlib
import os
import sys

import casadi as ca

#: IPOPT options used unless the config overrides them. The adaptive barrier update copes
#: markedly better with the eigenvalue-bound constraints than the monotone default.
DEFAULT_IPOPT = {"tol": 1e-8, "max_iter": 1000, "mu_strategy": "adaptive"}
#: Added to DEFAULT_IPOPT for the costs whose optimum is degenerate (a double eigenvalue on a
#: curve of optimal designs): there a limited-memory Hessian needs about 20 iterations where the
#: exact one needs 45-70, and no Hessian code is generated. Chosen by measurement
#: (docs/formulation.md, "Solver settings"); a start that fails is retried (nlp/solve.Solver).
LIMITED_MEMORY_IPOPT = {
    "hessian_approximation": "limited-memory",
    "limited_memory_max_history": 3,
    # the quasi-Newton term as extra rows of the KKT system: one MUMPS solve per step instead of
    # the Sherman-Morrison updates' several (4.5 against 7.0 ms per cond(M) solve, same iterates)
    "limited_memory_aug_solver": "extended",
    "fast_step_computation": "yes",
    "mumps_scaling": 0,
    "mumps_permuting_scaling": 0,
    "max_soc": 0,
    # a start this slow goes to the exact-Hessian retry sooner
    "max_iter": 300,
}
#: cond and sigma_min hold the minors' rows to 1e-12. IPOPT relaxes every inequality bound by
#: its bound_relax_factor (1e-8), capped at constr_viol_tol since IPOPT 3.14, and near the
#: optimum's double eigenvalue a minor's slack e lets the eigenvalue bound pass the eigenvalue
#: by about sqrt(e): with the default 1e-4 IPOPT stopped where the NLP's value lies 6.5e-5 from
#: the SVD's, failed verification and was retried (docs/formulation.md, "Solver settings").
TIGHT_FEASIBILITY = {"constr_viol_tol": 1e-12}
#: For M also the relaxation itself: with 1e-12 left, 20 of the benchmark's 33 cond(M) starts
#: ended 6.5e-7 from the SVD value. Not for J, where 7 of the 33 then ended unconverged.
TIGHT_RELAXATION = {"bound_relax_factor": 1e-14}
TUNED_COSTS = ("condition_number", "min_singular_value")


def tuned_ipopt(cost: str, jacobian: str = "M") -> dict:
    """The per-cost IPOPT settings added to DEFAULT_IPOPT (empty for the exact-Hessian costs)."""
    if cost not in TUNED_COSTS:
        return {}
    return LIMITED_MEMORY_IPOPT | TIGHT_FEASIBILITY | (TIGHT_RELAXATION if jacobian == "M" else {})


#: Options the toolbox sets itself so that solves stay quiet.
QUIET_IPOPT = {"print_level": 0, "sb": "yes"}


@contextlib.contextmanager
def silenced_stdout():
    # IPOPT writes its option errors from C to file descriptor 1; keep them off the terminal.
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def rejected_option(options: dict) -> tuple[str, str] | None:
    """(key, reason) of the first option IPOPT rejects, or None if IPOPT takes them all."""
    x = ca.SX.sym("x")
    for key, value in options.items():
        try:
            with silenced_stdout():
                ca.nlpsol(
                    "check", "ipopt", {"x": x, "f": x**2}, {"ipopt": {key: value} | QUIET_IPOPT, "print_time": False}
                )
        except RuntimeError as error:
            text = str(error)
            if "No such IPOPT option" in text:
                reason = "IPOPT has no such option"
            elif "type mismatch" in text:
                reason = f"IPOPT rejects the type of {value!r}"
            else:
                reason = f"IPOPT rejects the value {value!r}"
            return key, reason
    return None
