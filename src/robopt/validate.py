"""Checks of single input values, shared by every loader (design, path, scenario files).

Each raises :class:`robopt.errors.InputError` naming the field, the value and
what is allowed ("must be ..."), so every file gives the same kind of message.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

from .errors import InputError


def number(value, field: str, source: str | None = None, *, positive: bool = False,
           nonneg: bool = False, nonzero: bool = False) -> float:
    """``value`` as a finite float; bools and strings are refused."""
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputError(field, value, "must be a number", source)
    x = float(value)
    if not math.isfinite(x):
        raise InputError(field, value, "must be a finite number", source)
    if positive and x <= 0.0:
        raise InputError(field, value, "must be > 0", source)
    if nonneg and x < 0.0:
        raise InputError(field, value, "must be >= 0", source)
    if nonzero and x == 0.0:
        raise InputError(field, value, "must be a non-zero number", source)
    return x


def vector(value, field: str, length: int, source: str | None = None, *,
           positive: bool = False) -> tuple[float, ...]:
    """``value`` as a tuple of ``length`` finite floats."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise InputError(field, value, f"must be a list of {length} numbers", source)
    if len(value) != length:
        raise InputError(field, value, f"must be a list of {length} numbers (exactly {length})", source)
    return tuple(number(v, f"{field}[{i}]", source, positive=positive) for i, v in enumerate(value))
