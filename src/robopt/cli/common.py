"""Helpers shared by the subcommands: parsing lists, printing JSON safely."""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from ..errors import InputError

MAX_LIST = 10_000


def parse_floats(text: str, option: str, *, count: int | None = None,
                 minimum: int = 1) -> list[float]:
    """Parse 'a,b,c' into finite floats; InputError naming the option otherwise."""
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


def to_json(obj) -> str:
    """Serialise with NaN/inf refused (a bug, never silent output)."""
    return json.dumps(_plain(obj), allow_nan=False, separators=(",", ":"))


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
        return np.array(tm * arm.n if len(tm) == 1 else tm, dtype=float)
    tb = arm.torque_bounds()
    if tb is None and required:
        raise InputError("--torque-max", None, "is required: the design does not give "
                         "torque_max for every link", design)
    return tb
