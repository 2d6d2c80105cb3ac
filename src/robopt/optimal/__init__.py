"""The shared optimal-control layer of robopt's planners (CasADi + IPOPT).

Everything a planner that builds a nonlinear program needs, in one place:

* :mod:`robopt.optimal.symbolic` — the arm's inverse dynamics as CasADi
  expressions (:func:`casadi_torques`, :func:`external_torques`,
  :func:`motor_torques`), the closed form of
  :func:`robopt.dynamics.inverse_dynamics` (motor torques T12, T23, ...);
* :mod:`robopt.optimal.paths` — the path's symbolic form p(u) through one public
  hook, :func:`symbolic_path`, dispatching on the path type (new path types
  register with ``symbolic_path.register``);
* :mod:`robopt.optimal.solver` — IPOPT options and accepted statuses
  (:data:`IPOPT_OPTIONS`, :data:`ACCEPTED`, :func:`ipopt_solver`,
  :func:`accepted`);
* :mod:`robopt.optimal.starts` — multi-start with one record shape
  (:class:`StartRecord`, :func:`multistart`);
* :mod:`robopt.optimal.cache` — a cache of built solvers keyed by what defines
  them (:class:`SolverCache`, :func:`arm_key`, :func:`path_key`).

No CLI, web or plotting imports here (this is core).
"""

from .cache import SolverCache, arm_key, path_key
from .paths import symbolic_path
from .solver import (ACCEPTED, DEFAULT_SOLVE_SECONDS, IPOPT_OPTIONS, accepted, ipopt_options,
                     ipopt_solver, solve_seconds, solve_status)
from .starts import StartRecord, multistart
from .symbolic import casadi_torques, external_torques, motor_torques

__all__ = [
    "casadi_torques", "external_torques", "motor_torques", "symbolic_path",
    "IPOPT_OPTIONS", "ACCEPTED", "accepted", "ipopt_options", "ipopt_solver", "solve_status",
    "DEFAULT_SOLVE_SECONDS", "solve_seconds",
    "StartRecord", "multistart", "SolverCache", "arm_key", "path_key",
]
