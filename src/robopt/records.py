"""Run records built on the library side, for every front end (CLI and web).

``synthesis_record(result, arm, path, segments, terms)`` is the JSON record of a
synthesis (the keys ``robopt synthesize --json`` writes): the result's own
``to_dict()`` when it has one, else built here from its fields.  Front ends
call this instead of importing each other (the web app must not import
``robopt.cli``).

``RUN_KINDS`` is the one name each command records its runs under in the store;
``run_kind_aliases`` lists the older spellings a reader also accepts.
"""

from __future__ import annotations

import numpy as np

from .model import motor_names as torque_names

RUN_KINDS = {"synthesize": "synthesis", "simulate": "analysis", "plan": "plan", "maxspeed": "maxspeed",
             "pickplace": "pickplace"}
ALIASES = {"synthesis": ("synthesis", "synthesize"), "synthesize": ("synthesis", "synthesize")}


def run_kind_aliases(kind: str) -> tuple[str, ...]:
    """Every stored spelling of a run kind (the web app wrote ``synthesize`` before 0.2)."""
    return ALIASES.get(kind, (kind,))


def synthesis_record(r, arm, path, segments: int, terms: int) -> dict:
    """The JSON record of a :class:`robopt.synthesis.SynthesisResult`."""
    to_dict = getattr(r, "to_dict", None)
    if callable(to_dict):
        d = dict(to_dict())
        d.setdefault("segments", segments)
        d.setdefault("terms", terms)
        d.setdefault("path", path)
        return d
    return {
        "x": r.x, "structural_error": r.structural_error, "initial_error": r.initial_error,
        "position_rms": r.position_rms,
        "desired": r.desired, "generated": r.generated, "times": r.times, "speeds": r.speeds,
        "seconds": r.seconds, "converged": r.converged, "message": r.message, "nfev": r.nfev,
        "segments": segments, "terms": terms, "path": path,
        "torque_names": torque_names(arm.n),
        "start_ik": r.start_ik, "theta0_deg": np.degrees(r.arm.theta0),
        "starts": [dict(s) for s in r.starts],
        "violations": r.violations, "reached": r.reached,
        "units": {"length": arm.unit_names["length"], "torque": arm.unit_names["torque"],
                  "time": "s", "frequency": "rad/s"},
    }
