"""IPOPT through CasADi: the options every planner starts from and the accepted statuses."""

from __future__ import annotations

#: IPOPT return statuses counted as converged by every planner.
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: Options shared by every planner's IPOPT (quiet; tight tolerances; exact Hessian).
IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-10,
                 "acceptable_tol": 1e-7, "hessian_approximation": "exact",
                 "mu_strategy": "adaptive"}


def ipopt_options(**overrides) -> dict:
    """:data:`IPOPT_OPTIONS` with ``overrides`` (IPOPT option names); a new dict."""
    out = dict(IPOPT_OPTIONS)
    out.update(overrides)
    return out


def ipopt_solver(name: str, nlp: dict, **overrides):
    """``casadi.nlpsol(name, "ipopt", nlp, ...)`` with the shared options and ``overrides``."""
    import casadi as ca
    opts = {"ipopt": ipopt_options(**overrides), "print_time": 0, "show_eval_warnings": False}
    return ca.nlpsol(name, "ipopt", nlp, opts)


def solve_status(solver) -> tuple[str, int]:
    """(IPOPT return status, iteration count) of the solver's last call."""
    stats = solver.stats()
    return str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))


def accepted(status: str) -> bool:
    """True when an IPOPT status counts as converged (:data:`ACCEPTED`)."""
    return status in ACCEPTED


__all__ = ["ACCEPTED", "IPOPT_OPTIONS", "ipopt_options", "ipopt_solver", "solve_status",
           "accepted"]
