"""Point lists in CSV and JSON files, read into (K, 2) arrays and splines.

CSV: two columns ``x, y``; an optional header row naming the columns ``x``
and ``y`` (any order, other columns ignored); blank lines and lines starting
with ``#`` are skipped.

JSON: ``{"points": [[x, y], ...]}``, a bare list ``[[x, y], ...]``, or
``{"polylines": [[[x, y], ...], ...]}`` (a sketch of several strokes, joined
in order into one curve).
"""

from __future__ import annotations

import csv
import io
import json
import os

import numpy as np

from robopt import files
from robopt.errors import InputError
from robopt.validate import MAX_MAGNITUDE, magnitudes

from ._checks import MAX_FILE_BYTES, MAX_POINTS, as_points
from .splines import SplinePath


def read_text(filename, *, field="file", source=None, limit=MAX_FILE_BYTES):
    """Read a UTF-8 text file of at most ``limit`` bytes (bounded: :func:`robopt.files.read_text`)."""
    try:
        return files.read_text(filename, limit=limit, field=field, source=source)
    except InputError as exc:  # the caller names the source (or adds it later)
        raise InputError(exc.field, exc.value, exc.allowed, source) from None


def _number(text, field, source):
    try:
        value = float(text)
    except ValueError:
        raise InputError(field, text, "a number", source) from None
    if not np.isfinite(value) or abs(value) > MAX_MAGNITUDE:
        raise InputError(field, text, f"a finite number of magnitude at most {MAX_MAGNITUDE:g}", source)
    return value


def _header_columns(row):
    """Indices of the x and y columns if ``row`` is a header, else None."""
    names = [c.strip().lower() for c in row]
    try:
        [float(c) for c in names[:2]]
        return None
    except ValueError:
        pass
    if "x" not in names or "y" not in names:
        return False
    return names.index("x"), names.index("y")


def points_from_csv_text(text, *, source=None):
    """Parse CSV text into points, shape (K, 2), length units."""
    try:
        rows = [(n, r) for n, r in enumerate(csv.reader(io.StringIO(text)), start=1)
                if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    except csv.Error as exc:  # a field over csv.field_size_limit(), a NUL byte
        raise InputError("csv", str(exc)[:80], f"CSV fields of at most {csv.field_size_limit()} "
                         "characters, no NUL bytes", source) from None
    if not rows:
        raise InputError("points", "", "at least 2 rows of x, y", source)
    cols = _header_columns(rows[0][1])
    if cols is False:
        raise InputError("line 1", rows[0][1], "a header naming columns 'x' and 'y', or two numbers", source)
    if cols is not None:
        rows = rows[1:]
    ix, iy = cols if cols else (0, 1)
    if len(rows) > MAX_POINTS:
        raise InputError("points", f"{len(rows)} rows", f"at most {MAX_POINTS} points", source)
    out = np.empty((len(rows), 2))
    for k, (n, row) in enumerate(rows):
        if (cols is None and len(row) != 2) or len(row) <= max(ix, iy):
            raise InputError(f"line {n}", row, "two numbers x, y", source)
        out[k] = (_number(row[ix], f"line {n}", source), _number(row[iy], f"line {n}", source))
    return as_points(out, "points", source=source)


def points_from_json_data(data, *, source=None):
    """Points from parsed JSON (see the module docstring), shape (K, 2)."""
    if isinstance(data, list):
        return as_points(data, "points", source=source)
    if not isinstance(data, dict) or len(data) != 1 or not ({"points", "polylines"} & set(data)):
        shown = sorted(data) if isinstance(data, dict) else type(data).__name__
        raise InputError("json", shown, "exactly one key, 'points' or 'polylines', or a bare list of [x, y]", source)
    if "points" in data:
        return as_points(data["points"], "points", source=source)
    strokes = data["polylines"]
    if not isinstance(strokes, list) or not strokes:
        raise InputError("polylines", strokes, "a non-empty list of polylines [[x, y], ...]", source)
    parts = [as_points(s, f"polylines[{i}]", minimum=1, source=source) for i, s in enumerate(strokes)]
    return as_points(np.vstack(parts), "polylines", source=source)


def points_from_json_text(text, *, source=None):
    """Parse JSON text into points, shape (K, 2)."""
    data = files.parse_json(text, source)
    magnitudes(data, "points", source)  # |x| <= MAX_MAGNITUDE, as every number from a file
    return points_from_json_data(data, source=source)


def read_points(filename, *, fmt=None):
    """Points from a ``.csv`` or ``.json`` file, shape (K, 2).

    Parameters
    ----------
    filename : str or os.PathLike
    fmt : {'csv', 'json'} or None
        ``None`` picks by the file extension.
    """
    name = os.fspath(filename)
    fmt = fmt or os.path.splitext(name)[1].lower().lstrip(".")
    text = read_text(name)
    if fmt == "csv":
        return points_from_csv_text(text, source=name)
    if fmt == "json":
        return points_from_json_text(text, source=name)
    raise InputError("file", name, "a .csv or .json file", name)


def spline_from_points_file(filename, *, fmt=None, scale=1.0, offset=(0.0, 0.0),
                            closed=None, smoothing=None, **common):
    """A :class:`SplinePath` through the points of a CSV or JSON file.

    Each point becomes ``scale * (x, y) + offset``; see
    :class:`~robopt.paths.splines.SplinePath` for ``closed`` and ``smoothing``.
    """
    pts = read_points(filename, fmt=fmt) * float(scale) + np.asarray(offset, dtype=float)
    return SplinePath(pts, closed=closed, smoothing=smoothing, **common)


def write_points_csv(filename, points, *, header=True):
    """Write points (K, 2) as CSV with full float precision."""
    pts = as_points(points, "points", minimum=1)
    with open(os.fspath(filename), "w", encoding="utf-8", newline="") as fh:
        if header:
            fh.write("x,y\n")
        for x, y in pts:
            fh.write(f"{float(x)!r},{float(y)!r}\n")


def write_points_json(filename, points=None, *, polylines=None):
    """Write ``{"points": ...}`` or, given ``polylines``, ``{"polylines": ...}``."""
    if (points is None) == (polylines is None):
        raise InputError("points", None, "exactly one of points or polylines")
    if points is not None:
        data = {"points": as_points(points, "points", minimum=1).tolist()}
    else:
        data = {"polylines": [as_points(p, "polylines", minimum=1).tolist() for p in polylines]}
    with open(os.fspath(filename), "w", encoding="utf-8") as fh:
        json.dump(data, fh)
