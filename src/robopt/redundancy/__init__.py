"""Optimised redundancy at constant speed: the held angle as a smooth function of s.

:mod:`robopt.planning` holds n − 2 absolute angles *constant* and solves the
remaining pair in closed form.  Here the held angles vary along the path —
``h(s)``, a short Fourier series in the lap's phase for a closed path (plus
``turns`` whole revolutions over the lap), a Legendre polynomial in s for an
open one — and are chosen to maximise the top constant speed V*.

At constant speed with no gravity, web motion or load, ω = V θ'(s) and
α = V² θ''(s), so the motor torques are exactly T(s) = V² τ(s) with
τ = inverse_dynamics(θ, θ', θ'').  V* = min_{i,s} sqrt(Tmax_i / |τ_i(s)|), and
maximising it is minimising ``z = max_{i,s} |τ_i(s)| / Tmax_i``: an epigraph
problem (minimise z subject to ±τ_i(s_k)/Tmax_i ≤ z at K samples) solved by
SLSQP over the few coefficients.  The same coefficients minimise the peak
torque ratio max_i |T_i|/Tmax_i at *any* given speed (T = V² τ), so
"minimise the peak torque at speed V" is the same problem (see
:meth:`RedundancyResult.peak_ratio_at`).  As in :func:`robopt.planning.max_speed`
the motion passes s = 0 already at speed V (not from rest).

Exact rates along the path (held angles ``h``, free pair ``a, b``)::

    J_free θ'_free  = p'(s)  − J_held h'(s)
    J_free θ''_free = p''(s) − J_held h''(s) + Σ_i L_i u(θ_i) θ'_i²

with u(θ) = (cos θ, sin θ); the pair's angles come from the two-link closed
form given the held ones.  After the optimisation V* is re-evaluated on a fine
grid (``check_samples``) and each near-binding peak is polished in continuous s
(bounded Brent search), so max |T|/Tmax ≤ 1 holds at V* between samples too.

Units: design units (ft or m, s; torques lb·ft or N·m); angles are ABSOLUTE
link angles in radians inside, links indexed 0..n−1 (1..n and motors T12, T23,
... in outputs).

Modules, one concern each:

- :mod:`~robopt.redundancy.defaults` — tuning defaults (grids, starts, Hessian);
- :mod:`~robopt.redundancy.bases` — Fourier, Legendre and cubic B-spline bases in s;
- :mod:`~robopt.redundancy.held` — :class:`HeldAngle`, :func:`fit_held_angle`,
  :func:`held_angle_ik` (the exact kernel along the path);
- :mod:`~robopt.redundancy.transcriptions` — the CasADi ratio functions, the
  epigraph solvers and the node transcriptions;
- :mod:`~robopt.redundancy.check` — the exact fine-grid check of V*;
- :mod:`~robopt.redundancy.result` — :class:`RedundancyResult`;
- :mod:`~robopt.redundancy.optimise` — :func:`optimise_redundancy` and its open lap.

Public API: :func:`optimise_redundancy`, :class:`RedundancyResult`,
:class:`HeldAngle`, :func:`fit_held_angle`, :func:`held_angle_ik`.  The other
names below are what ``robopt.redundancy`` exported before it became a package
(kept so that ``from robopt.redundancy import X`` keeps working).
"""

from __future__ import annotations

import math  # noqa: F401 - exported by the former module
import time  # noqa: F401
from dataclasses import dataclass, field  # noqa: F401

import numpy as np  # noqa: F401
from scipy.optimize import minimize_scalar  # noqa: F401

from ..dynamics import inverse_dynamics  # noqa: F401
from ..errors import ConvergenceError, InfeasibleError, InputError  # noqa: F401
from ..ik import held_pair_ik  # noqa: F401
from ..model import Arm  # noqa: F401
from ..optimal import accepted, casadi_torques, ipopt_solver  # noqa: F401 - casadi_torques re-exported
from ..planning import (max_speed, motor_names, path_frames, path_table,  # noqa: F401
                        torque_bounds)
from .defaults import (CHECK_SAMPLES, DEFAULT_SAMPLES, DEFAULT_TERMS, FREE_NODES,  # noqa: F401
                       HESSIAN, KNOTS, MIN_SIN, OFFSETS, OPEN_CRANK, OPEN_PARK, OPEN_SPLINE,
                       PARKS)
from .held import HeldAngle, fit_held_angle, held_angle_ik
from .optimise import optimise_redundancy
from .result import RedundancyResult

__all__ = ["optimise_redundancy", "RedundancyResult", "HeldAngle", "DEFAULT_TERMS",
           "casadi_torques", "fit_held_angle", "held_angle_ik"]
