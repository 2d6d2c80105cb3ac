"""Which points a study evaluates: full grid, Sobol / LHS samples, NSGA-II.

Points are dicts {variable name: value}.  Sampling uses scipy.stats.qmc
(seeded); NSGA-II is pymoo's, driven through its ask-and-tell interface so
each generation is one batch of evaluations on the cluster.  Categorical
variables (motors, listed values) are encoded as a continuous u in [0, k)
and decoded by floor.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import warnings

import numpy as np

from .spec import Study

PENALTY = 1e30


def point_key(point: dict) -> str:
    """A stable key of a point (values rounded to 12 significant digits)."""
    norm = {k: (v if isinstance(v, str) else float(f"{float(v):.12g}"))
            for k, v in sorted(point.items())}
    return hashlib.sha256(json.dumps(norm, sort_keys=True).encode()).hexdigest()[:20]


def _from_units(study: Study, U: np.ndarray) -> list[dict]:
    return [{v.name: v.from_unit(float(u)) for v, u in zip(study.variables, row)} for row in U]


def grid_points(study: Study) -> list[dict]:
    axes = [v.grid_values(study.method["steps"]) for v in study.variables]
    return [dict(zip([v.name for v in study.variables], combo))
            for combo in itertools.product(*axes)]


def sample_points(study: Study) -> list[dict]:
    from scipy.stats import qmc
    d, n, seed = len(study.variables), study.method["samples"], study.method["seed"]
    if study.method["kind"] == "sobol":
        eng = qmc.Sobol(d, scramble=True, seed=seed)
        with warnings.catch_warnings():  # balance properties want 2^m points; any n is allowed
            warnings.simplefilter("ignore")
            U = eng.random(n)
    else:
        U = qmc.LatinHypercube(d, seed=seed).random(n)
    return _from_units(study, U)


def fixed_points(study: Study) -> list[dict]:
    """The points of a grid / Sobol / LHS study, in a fixed order."""
    return grid_points(study) if study.method["kind"] == "grid" else sample_points(study)


def _bounds(study: Study):
    lo, hi = [], []
    for v in study.variables:
        if v.categorical or v.values is not None:
            k = len(v.choices if v.categorical else v.values)
            lo.append(0.0)
            hi.append(k - 1e-9)
        else:
            lo.append(v.lo)
            hi.append(v.hi if v.hi > v.lo else v.lo + 1e-12)
    return np.array(lo), np.array(hi)


def _decode(study: Study, x: np.ndarray) -> dict:
    out = {}
    for v, xi in zip(study.variables, x):
        if v.categorical:
            out[v.name] = v.choices[min(len(v.choices) - 1, int(np.floor(xi)))]
        elif v.values is not None:
            out[v.name] = v.values[min(len(v.values) - 1, int(np.floor(xi)))]
        else:
            out[v.name] = float(min(max(xi, v.lo), v.hi))
    return out


def nsga2(study: Study, evaluate_batch):
    """Run NSGA-II; ``evaluate_batch(points) -> records`` (same order).

    Infeasible or failed designs get a constraint violation > 0 (pymoo's
    feasibility-first rule), so they never enter the front."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.problem import Problem
    from pymoo.problems.static import StaticProblem
    from pymoo.termination import get_termination

    lo, hi = _bounds(study)
    nobj = len(study.objectives)
    problem = Problem(n_var=len(lo), n_obj=nobj, n_ieq_constr=1, xl=lo, xu=hi)
    algo = NSGA2(pop_size=study.method["population"], eliminate_duplicates=True)
    algo.setup(problem, termination=get_termination("n_gen", study.method["generations"]),
               seed=study.method["seed"], verbose=False)
    signs = np.array([-1.0 if s == "max" else 1.0 for s in study.senses()])
    while algo.has_next():
        pop = algo.ask()
        X = pop.get("X")
        points = [_decode(study, x) for x in X]
        recs = evaluate_batch(points)
        F = np.full((len(points), nobj), PENALTY)
        G = np.ones((len(points), 1))
        for i, r in enumerate(recs):
            if r["status"] == "ok":
                F[i] = signs * np.array([r["objectives"][o] for o in study.objectives])
                G[i] = -1.0
            elif r["status"] == "infeasible":
                G[i] = 1.0
            else:
                G[i] = 2.0
        Evaluator().eval(StaticProblem(problem, F=F, G=G), pop)
        algo.tell(infills=pop)


def pareto_indices(objs: np.ndarray, senses) -> list[int]:
    """Indices of the non-dominated rows of ``objs`` (pymoo's non-dominated sorting)."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    if len(objs) == 0:
        return []
    F = objs * np.array([-1.0 if s == "max" else 1.0 for s in senses])
    front = NonDominatedSorting().do(F, only_non_dominated_front=True)
    return sorted(int(i) for i in front)
