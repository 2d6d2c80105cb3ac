"""Helpers shared by the subcommands: parsing lists, printing JSON safely."""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from ..errors import InputError, NonFiniteError
from ..validate import MAX_MAGNITUDE, torque_bounds

MAX_LIST = 10_000


def parse_floats(text: str, option: str, *, count: int | None = None,
                 minimum: int = 1, max_abs: float = MAX_MAGNITUDE) -> list[float]:
    """Parse 'a,b,c' into finite floats with |x| <= max_abs; InputError naming the option otherwise."""
    if text is None:
        raise InputError(option, text, "is required", "command line")
    parts = [p.strip() for p in str(text).split(",") if p.strip() != ""]
    if len(parts) > MAX_LIST:
        raise InputError(option, f"{len(parts)} values", f"at most {MAX_LIST} values", "command line")
    out = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise InputError(option, text, "must be comma-separated numbers", "command line") from None
        if not math.isfinite(v):
            raise InputError(option, text, "values must be finite", "command line")
        if abs(v) > max_abs:
            raise InputError(option, text, f"values must be of magnitude at most {max_abs:g} "
                             "(docs/limits.md)", "command line")
        out.append(v)
    if count is not None and len(out) != count:
        raise InputError(option, text, f"needs exactly {count} comma-separated numbers", "command line")
    if len(out) < minimum:
        raise InputError(option, text, f"needs at least {minimum} number(s)", "command line")
    return out


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_atomic(path, text: str) -> None:
    """Write via a temporary file and rename, so a killed run leaves no half file."""
    from pathlib import Path
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def first_non_finite(obj, path: str = "") -> tuple[str, float] | None:
    """(key path, value) of the first NaN/inf float in a JSON-ready structure, or None."""
    stack = [(path, obj)]
    while stack:
        where, node = stack.pop()
        if isinstance(node, dict):
            stack.extend((f"{where}.{k}" if where else str(k), v) for k, v in reversed(list(node.items())))
        elif isinstance(node, (list, tuple)):
            stack.extend((f"{where}[{i}]", v) for i, v in reversed(list(enumerate(node))))
        elif isinstance(node, float) and not math.isfinite(node):
            return where or "result", node
    return None


def to_json(obj) -> str:
    """Serialise; a NaN/inf anywhere raises :class:`~robopt.errors.NonFiniteError` (exit 1,
    one line naming the key) — never a ValueError traceback, never non-standard JSON."""
    data = _plain(obj)
    bad = first_non_finite(data)
    if bad is not None:
        raise NonFiniteError(*bad)
    return json.dumps(data, allow_nan=False, separators=(",", ":"))


def emit_json(obj, stream=None) -> None:
    stream = stream or sys.stdout
    stream.write(to_json(obj) + "\n")
    stream.flush()


def torque_bounds_option(text, arm, *, required: bool, design: str = "design"):
    """--torque-max: one |T| bound for every motor or one per motor (> 0); else the
    design's ``torque_max`` of every link.  None if neither and not ``required``."""
    if text is not None:
        tm = parse_floats(text, "--torque-max")
        if len(tm) not in (1, arm.n):
            raise InputError("--torque-max", text, f"needs 1 or {arm.n} comma-separated numbers",
                             "command line")
        if any(v <= 0 for v in tm):
            raise InputError("--torque-max", text, "values must be > 0", "command line")
        return torque_bounds(tm, arm.n, "--torque-max", "command line")  # the one normalisation
    tb = arm.torque_bounds()
    if tb is None and required:
        raise InputError("--torque-max", None, "is required: the design does not give "
                         "torque_max for every link", design)
    return tb



#: The elbow branch on the command line: 1 (or "down") and -1 (or "up"), as `robopt ik`
#: spells it (docs/output.md, naming); the sign of sin(θ_b − θ_a) of the solved pair.
ELBOW_SPELLINGS = {"1": 1, "+1": 1, "down": 1, "-1": -1, "up": -1}


def elbow_value(text):
    """argparse ``type`` for ``--elbow``: 1|-1 (aliases down|up) -> +1 / -1."""
    import argparse
    key = str(text).strip().lower()
    if key not in ELBOW_SPELLINGS:
        raise argparse.ArgumentTypeError(f"invalid elbow {text!r}: allowed 1, -1 (or down, up)")
    return ELBOW_SPELLINGS[key]
