"""Multi-start: try every start, keep the best accepted one, one record per start."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field


@dataclass(frozen=True, kw_only=True)
class StartRecord:
    """What one start gave.

    label : how the start was made.   status : the solver's status (or why the
    start was rejected).   converged : the status is accepted.   objective : the
    solver's objective at the end (NaN if none).   seconds : wall time.
    iterations : solver iterations (−1 unknown).   values : planner-specific
    figures (e.g. ``v_max``, ``lap_time``, ``turns``, ``elbow``), merged into
    :meth:`to_dict`.
    """

    label: str
    status: str
    converged: bool = False
    objective: float = math.nan
    seconds: float = 0.0
    iterations: int = -1
    values: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain dict: label, status, converged, objective (None if NaN), seconds,
        iterations, then ``values``."""
        d = {"label": self.label, "status": self.status, "converged": bool(self.converged),
             "objective": self.objective if math.isfinite(self.objective) else None,
             "seconds": self.seconds, "iterations": self.iterations}
        for k, v in self.values.items():
            d[k] = None if isinstance(v, float) and not math.isfinite(v) else v
        return d


def multistart(starts, solve):
    """Run ``solve(label, start)`` for each ``(label, start)``; keep the lowest objective.

    ``solve`` returns ``(record, payload)``: a :class:`StartRecord` and anything
    the planner needs to rebuild the result (ignored unless the record
    converged).  A start that raises one of robopt's errors is recorded with
    its message.  Returns ``(best_record, best_payload, records)``;
    ``best_record`` is None if no start converged.
    """
    from ..errors import RobotError
    records, best = [], None
    for label, start in starts:
        t0 = time.perf_counter()
        try:
            rec, payload = solve(label, start)
        except RobotError as exc:
            rec, payload = StartRecord(label=label, status=f"rejected: {exc}",
                                       seconds=time.perf_counter() - t0), None
        records.append(rec)
        if rec.converged and math.isfinite(rec.objective) and (
                best is None or rec.objective < best[0].objective):
            best = (rec, payload)
    if best is None:
        return None, None, records
    return best[0], best[1], records


__all__ = ["StartRecord", "multistart"]
