"""Validation helpers shared by the path constructors and loaders.

Every helper raises :class:`robopt.errors.InputError` naming the field, the
value and what is allowed; callers that know the file add the ``source``.
"""

from __future__ import annotations


import numpy as np

from robopt.errors import InputError
from robopt.validate import number, vector

#: Largest number of points accepted from a file, a sketch or a constructor.
MAX_POINTS = 100_000

#: Largest file read by any path loader (bytes).
MAX_FILE_BYTES = 5 * 1024 * 1024

#: Values of the ``frame`` field.
FRAMES = ("absolute", "web")


def as_float(value, field, *, positive=False, nonzero=False, source=None):
    """Return ``value`` as a finite float; bools and strings are refused."""
    return number(value, field, source, positive=positive, nonzero=nonzero)


def as_vector(value, field, length=2, *, positive=False, source=None):
    """Return ``value`` as a tuple of ``length`` finite floats."""
    return vector(value, field, length, source, positive=positive)


def as_points(value, field, *, minimum=2, source=None):
    """Return ``value`` as a read-only float array of shape (K, 2).

    Accepts a nested list ``[[x, y], ...]`` or an array; refuses ragged input,
    non-finite numbers, fewer than ``minimum`` or more than :data:`MAX_POINTS`
    points.
    """
    if isinstance(value, np.ndarray):
        arr = value.astype(float, copy=True)
    else:
        if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
            raise InputError(field, value, "a list of [x, y] pairs", source)
        if len(value) > MAX_POINTS:
            raise InputError(field, f"{len(value)} points", f"at most {MAX_POINTS} points", source)
        rows = [as_vector(p, f"{field}[{i}]", source=source) for i, p in enumerate(value)]
        arr = np.array(rows, dtype=float).reshape(-1, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(field, f"array of shape {arr.shape}", "shape (K, 2): [x, y] pairs", source)
    if arr.shape[0] > MAX_POINTS:
        raise InputError(field, f"{arr.shape[0]} points", f"at most {MAX_POINTS} points", source)
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise InputError(f"{field}[{bad}]", arr[bad].tolist(), "finite numbers", source)
    if arr.shape[0] < minimum:
        raise InputError(field, arr.tolist(), f"at least {minimum} points", source)
    arr.flags.writeable = False
    return arr


def as_bool(value, field, *, source=None):
    """Return ``value`` if it is a bool (``true``/``false`` in TOML)."""
    if not isinstance(value, bool):
        raise InputError(field, value, "true or false", source)
    return value


def as_str(value, field, *, source=None, max_len=10_000):
    """Return ``value`` if it is a string no longer than ``max_len``."""
    if not isinstance(value, str):
        raise InputError(field, value, "a string", source)
    if len(value) > max_len:
        raise InputError(field, value, f"a string of at most {max_len} characters", source)
    return value


def check_frame(frame, *, source=None):
    """Return ``frame`` if it is one of :data:`FRAMES`."""
    if frame not in FRAMES:
        raise InputError("frame", frame, "'absolute' or 'web'", source)
    return frame


def check_name(name, *, source=None):
    """Return ``name`` if it is ``None`` or a short string."""
    if name is None:
        return None
    return as_str(name, "name", source=source, max_len=200)


def drop_repeats(points, *, rel_tol=1e-12):
    """Remove consecutive points closer than ``rel_tol`` times the extent.

    Parameters
    ----------
    points : ndarray, shape (K, 2)

    Returns
    -------
    ndarray, shape (K', 2), K' <= K
        The first of each run of coincident points is kept.
    """
    extent = float(np.max(np.ptp(points, axis=0))) if len(points) else 0.0
    step = np.hypot(*np.diff(points, axis=0).T)
    keep = np.concatenate(([True], step > rel_tol * max(extent, np.finfo(float).tiny)))
    return points[keep]
