"""IPOPT through CasADi: the options every planner starts from and the accepted statuses."""

from __future__ import annotations

#: IPOPT return statuses counted as converged by every planner.
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: Options shared by every planner's IPOPT (quiet; tight tolerances; exact Hessian).
IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-10,
                 "acceptable_tol": 1e-7, "hessian_approximation": "exact",
                 "mu_strategy": "adaptive"}


#: Every planner's option set, by name (each complete; callers add ``max_iter`` and the like):
#: "shared" the free-redundancy transcription's (:data:`IPOPT_OPTIONS`); "epigraph" the
#: optimised redundancy's epigraph over held-angle coefficients (its Hessian is chosen per
#: call); "nodes" the all-angle node transcriptions of the optimised redundancy.
PRESETS = {
    "shared": IPOPT_OPTIONS,
    "epigraph": {"print_level": 0, "sb": "yes", "tol": 1e-9, "acceptable_tol": 1e-6,
                 "acceptable_iter": 5},
    "nodes": {"print_level": 0, "sb": "yes", "tol": 1e-10, "acceptable_tol": 1e-7,
              "mu_strategy": "adaptive"},
}


#: Wall-time budget of one IPOPT solve, s (IPOPT stops with "Maximum_WallTime_Exceeded",
#: which no planner accepts: the command then exits 1 naming the status).  Raise it with
#: the environment variable ROBOPT_SOLVE_SECONDS (docs/limits.md).
DEFAULT_SOLVE_SECONDS = 300.0


def solve_seconds() -> float:
    """The wall-time budget of one solve: $ROBOPT_SOLVE_SECONDS or :data:`DEFAULT_SOLVE_SECONDS`."""
    import math
    import os
    text = os.environ.get("ROBOPT_SOLVE_SECONDS")
    if text is None:
        return DEFAULT_SOLVE_SECONDS
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and 0 < v <= 1e6):
        from ..errors import InputError
        raise InputError("ROBOPT_SOLVE_SECONDS", text, "a number of seconds in (0, 1e6]",
                         "environment")
    return v


def ipopt_options(preset: str = "shared", **overrides) -> dict:
    """The option set ``preset`` (:data:`PRESETS`) with ``overrides`` (IPOPT option names)
    and the wall-time budget ``max_wall_time`` (:func:`solve_seconds`); a new dict."""
    if preset not in PRESETS:
        from ..errors import InputError
        raise InputError("preset", preset, f"must be one of {sorted(PRESETS)}", "optimal")
    out = dict(PRESETS[preset])
    out["max_wall_time"] = solve_seconds()
    out.update(overrides)
    return out


def ipopt_solver(name: str, nlp: dict, preset: str = "shared", **overrides):
    """``casadi.nlpsol(name, "ipopt", nlp, ...)`` with the options of ``preset`` and
    ``overrides`` (quiet: no timing print, no evaluation warnings)."""
    import casadi as ca
    opts = {"ipopt": ipopt_options(preset, **overrides), "print_time": 0,
            "show_eval_warnings": False}
    return ca.nlpsol(name, "ipopt", nlp, opts)


def solve_status(solver) -> tuple[str, int]:
    """(IPOPT return status, iteration count) of the solver's last call."""
    stats = solver.stats()
    return str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))


def accepted(status: str) -> bool:
    """True when an IPOPT status counts as converged (:data:`ACCEPTED`)."""
    return status in ACCEPTED


__all__ = ["ACCEPTED", "IPOPT_OPTIONS", "PRESETS", "DEFAULT_SOLVE_SECONDS", "solve_seconds",
           "ipopt_options", "ipopt_solver", "solve_status", "accepted"]
