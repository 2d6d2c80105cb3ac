"""One validation vocabulary for every value that enters robopt.

Design, path and scenario files, the CLI's value parsers (``robopt.cli.common``)
and other loaders (the study file) check their values with these functions, so
every refusal is one :class:`robopt.errors.InputError` with one message style::

    SOURCE: field 'FIELD' = VALUE: ALLOWED

(links named 1..n in the message: ``link 2.mass``; ``InputError.field`` keeps the
data path ``link[1].mass``).  Limits are documented in ``docs/limits.md``.

Stable public functions (keep these names and signatures):

``number(value, field, source=None, *, positive, nonneg, nonzero, lo, hi, max_abs)``
    a finite float within a range; huge integers (400 or 5000 digits) refused
    without overflow.
``integer(value, field, source=None, *, lo, hi)``
    an int (not a bool, not a float) within [lo, hi].
``vector(value, field, length, source=None, *, positive, lo, hi, max_abs)``
    a tuple of ``length`` finite floats.
``string(value, field, source=None, *, max_len, empty, control)``
    a str (a list or table where a string belongs is refused by name), without
    control characters unless ``control=True``.
``boolean(value, field, source=None)``
    ``true`` / ``false`` only.
``choice(value, field, choices, source=None)``
    one of the given strings (unhashable values are refused, not a TypeError).
``table(value, field, source=None)`` / ``keys(table, allowed, where, source=None, *, required)``
    a dict, and only known keys (required ones present).
``torque_bounds(values, n, field, source=None)``
    one |T| bound for every motor or one per motor, each > 0: an (n,) array.
``magnitudes(obj, field, source=None, *, max_abs)``
    every number in parsed data finite and within ``max_abs`` (path files).
``nesting(obj, field, source=None, *, max_depth, max_items)``
    parsed JSON/TOML no deeper than ``max_depth`` and with at most ``max_items``
    values in all.
``link_field(i, key)``
    the data path of a per-link field: ``link_field(0, "mass") == "link[0].mass"``.

Constants: :data:`MAX_MAGNITUDE` (default bound on |x| of any number),
:data:`MAX_DEPTH`, :data:`MAX_ITEMS`, :data:`MAX_STARTS`, :data:`MAX_GUESS`, :data:`MAX_INT`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from numbers import Integral, Real

import numpy as np

from .errors import InputError

#: Default bound on |x| for any number from a file or the command line.  Larger
#: values are refused at input: they overflow later (1e308 squared, 1/1e-308).
MAX_MAGNITUDE = 1e15

#: Smallest non-zero |x| of a number option on the command line (subnormal values overflow
#: when inverted: 1 / 1e-320 is inf).
MIN_MAGNITUDE = 1e-300

#: Largest nesting of lists/tables in a parsed file (a design needs 3).
MAX_DEPTH = 32

#: Largest number of values (leaves and containers) in one parsed file.
MAX_ITEMS = 2_000_000

#: Largest integer of any integer option or field (seeds, counts, ids): 2^63 - 1, the
#: largest SQLite INTEGER and numpy int64.
MAX_INT = 2 ** 63 - 1

#: Largest ``--starts`` of ``synthesize`` on the command line (the web API allows 10).
MAX_STARTS = 100

#: Largest |x| of a Fourier design vector given as a guess (lb*ft or N*m, rad/s):
#: beyond it one trial integration already needs millions of steps.
MAX_GUESS = 1e4

_FLOAT_MAX_BITS = 1024  # |int| >= 2**1024 does not fit a float

# C0/C1 control characters (tab, newline, carriage return allowed), and lone surrogates
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff]")


def link_field(i: int, key: str | None = None) -> str:
    """Data path of link ``i`` (0-based in code); the message shows ``link i+1``."""
    return f"link[{i}]" + (f".{key}" if key else "")


def _range_text(lo, hi, lo_open=False, hi_open=False) -> str:
    a = "(" if lo_open else "["
    b = ")" if hi_open else "]"
    return f"{a}{lo:g}, {hi:g}{b}"


def number(value, field: str, source: str | None = None, *, positive: bool = False,
           nonneg: bool = False, nonzero: bool = False, lo: float | None = None,
           hi: float | None = None, max_abs: float | None = None) -> float:
    """``value`` as a finite float; bools, strings, lists and integers beyond float range are refused.

    ``positive`` (> 0), ``nonneg`` (>= 0), ``nonzero``, ``lo``/``hi`` (inclusive)
    and ``max_abs`` (|x| <= max_abs; None: any finite value — the Python API's curves
    accept any scale; file loaders pass :data:`MAX_MAGNITUDE` or use :func:`magnitudes`).
    """
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputError(field, value, "must be a number", source)
    if isinstance(value, Integral) and int(value).bit_length() >= _FLOAT_MAX_BITS:
        bound = min(b for b in (max_abs, hi, 1.7e308) if b is not None)
        raise InputError(field, value, f"must be a finite number of magnitude at most {bound:g}", source)
    try:
        x = float(value)
    except (OverflowError, ValueError):
        raise InputError(field, value, "must be a finite number", source) from None
    if not math.isfinite(x):
        raise InputError(field, value, "must be a finite number", source)
    if max_abs is not None and abs(x) > max_abs:
        raise InputError(field, value, f"must be a number of magnitude at most {max_abs:g}", source)
    if positive and x <= 0.0:
        raise InputError(field, value, "must be > 0", source)
    if nonneg and x < 0.0:
        raise InputError(field, value, "must be >= 0", source)
    if nonzero and x == 0.0:
        raise InputError(field, value, "must be a non-zero number", source)
    if lo is not None and x < lo:
        raise InputError(field, value, f"must be >= {lo:g}" + (f" (and <= {hi:g})" if hi is not None else ""),
                         source)
    if hi is not None and x > hi:
        raise InputError(field, value, f"must be <= {hi:g}" + (f" (and >= {lo:g})" if lo is not None else ""),
                         source)
    return x


def integer(value, field: str, source: str | None = None, *, lo: int | None = None,
            hi: int | None = None) -> int:
    """``value`` as an int in [lo, hi]; bools, floats and strings are refused."""
    allowed = ("an integer" if lo is None and hi is None else
               f"an integer from {lo} to {hi}" if lo is not None and hi is not None else
               f"an integer >= {lo}" if lo is not None else f"an integer <= {hi}")
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)):
        raise InputError(field, value, f"must be {allowed}", source)
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise InputError(field, value, f"must be {allowed}", source)
    return v


def vector(value, field: str, length: int, source: str | None = None, *,
           positive: bool = False, lo: float | None = None, hi: float | None = None,
           max_abs: float | None = None, per_link: bool = False) -> tuple[float, ...]:
    """``value`` as a tuple of ``length`` finite floats (elements checked as :func:`number`).

    ``per_link``: element i belongs to link i + 1, and the message says so
    (``initial.omega (link 2)``; ``InputError.field`` stays ``initial.omega[1]``).
    """
    what = " (one per link)" if per_link else ""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__"):
        raise InputError(field, value, f"must be a list of {length} numbers{what}", source)
    if len(value) != length:
        raise InputError(field, value, f"must be a list of {length} numbers (exactly {length}){what}", source)
    out = []
    for i, v in enumerate(value):
        try:
            out.append(number(v, f"{field}[{i}]", source, positive=positive, lo=lo, hi=hi, max_abs=max_abs))
        except InputError as exc:
            if not per_link:
                raise
            raise InputError(exc.field, exc.value, exc.allowed, source,
                             label=f"{field} (link {i + 1})") from None
    return tuple(out)


def string(value, field: str, source: str | None = None, *, max_len: int = 10_000,
           empty: bool = True, control: bool = False) -> str:
    """``value`` if it is a string of at most ``max_len`` characters (non-empty unless ``empty``)
    without control characters (tab, newline and carriage return excepted; ``control=True``
    allows them): they are not text, and XML (URDF, SVG, the HTML report) cannot hold them."""
    if not isinstance(value, str):
        raise InputError(field, value, f"must be a string (text in quotes), not a {_kind(value)}", source)
    if len(value) > max_len:
        raise InputError(field, value, f"must be a string of at most {max_len} characters", source)
    if not control:
        bad = _CONTROL.search(value)
        if bad is not None:
            raise InputError(field, value, f"must be text without control characters (it has "
                             f"U+{ord(bad.group()):04X} at character {bad.start() + 1})", source)
    if not empty and not value.strip():
        raise InputError(field, value, "must be a non-empty string", source)
    return value


def boolean(value, field: str, source: str | None = None) -> bool:
    """``value`` if it is a bool (``true``/``false``)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(field, value, "must be true or false", source)
    return bool(value)


def choice(value, field: str, choices, source: str | None = None):
    """``value`` if it is one of ``choices`` (compared as equal values of the same type)."""
    options = tuple(choices)
    for c in options:
        if type(value) is type(c) and value == c:
            return c
    shown = ", ".join(repr(c) if isinstance(c, str) else str(c) for c in options)
    raise InputError(field, value, f"must be one of {shown}", source)


def table(value, field: str, source: str | None = None) -> dict:
    """``value`` if it is a table (dict)."""
    if not isinstance(value, Mapping):
        raise InputError(field, value, f"must be a table, not a {_kind(value)}", source)
    return value


def keys(value, allowed, where: str = "", source: str | None = None, *, required=()) -> dict:
    """``value`` if it is a table whose keys are all in ``allowed`` and ``required`` are present."""
    table(value, where or "file", source)
    allowed = set(allowed)
    for key in value:
        if key not in allowed:
            raise InputError(f"{where}.{key}" if where else str(key), value[key],
                             f"unknown key; allowed: {', '.join(sorted(allowed))}", source)
    for key in required:
        if key not in value:
            raise InputError(f"{where}.{key}" if where else key, None, "is required", source)
    return value


def torque_bounds(values, n: int, field: str = "torque_max", source: str | None = None) -> np.ndarray:
    """One |T| bound for every motor or one per motor (each finite, > 0) as an (n,) array."""
    if isinstance(values, (Real, np.floating, np.integer)) and not isinstance(values, bool):
        values = [values]
    if isinstance(values, (str, bytes, Mapping)) or not hasattr(values, "__len__") \
            or len(values) not in (1, n):
        raise InputError(field, values, f"needs 1 or {n} numbers > 0 (one per motor)", source)
    out = [number(v, f"{field}[{i}]" if len(values) > 1 else field, source, positive=True)
           for i, v in enumerate(values)]
    return np.array(out * n if len(out) == 1 else out, dtype=float)


def nesting(obj, field: str = "file", source: str | None = None, *, max_depth: int = MAX_DEPTH,
            max_items: int = MAX_ITEMS) -> None:
    """Refuse parsed data nested deeper than ``max_depth`` or with more than ``max_items`` values.

    Iterative (no recursion), so it is safe on any input a parser returned.
    """
    stack = [(obj, 1)]
    count = 0
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > max_items:
            raise InputError(field, f"more than {max_items} values", f"at most {max_items} values", source)
        if isinstance(node, Mapping):
            children = node.values()
        elif isinstance(node, (list, tuple)):
            children = node
        else:
            continue
        if depth > max_depth:
            raise InputError(field, f"nested {depth} deep", f"lists/tables nested at most {max_depth} deep",
                             source)
        stack.extend((c, depth + 1) for c in children)


def magnitudes(obj, field: str = "file", source: str | None = None, *,
               max_abs: float = MAX_MAGNITUDE) -> None:
    """Refuse any number in parsed data (dicts, lists) with |x| > ``max_abs``, non-finite,
    or an integer beyond float range; the message names the key path (``u_range[1]``).

    For loaders whose values reach constructors that accept any finite value (path files).
    Iterative, so safe on any parsed input.
    """
    stack = [(field, obj, True)]
    while stack:
        where, node, top = stack.pop()
        if isinstance(node, Mapping):
            stack.extend((k if top else f"{where}.{k}", v, False) for k, v in node.items())
        elif isinstance(node, (list, tuple)):
            stack.extend((f"{where}[{i}]", v, False) for i, v in enumerate(node))
        elif isinstance(node, (Real, np.floating, np.integer)) and not isinstance(node, bool):
            number(node, where, source, max_abs=max_abs)


def _kind(value) -> str:
    if isinstance(value, Mapping):
        return "table"
    if isinstance(value, (list, tuple)):
        return "list"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (Real, np.floating, np.integer)):
        return "number"
    if isinstance(value, str):
        return "string"
    return type(value).__name__
