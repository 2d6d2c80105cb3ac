"""TOML path files: :func:`load_path`, :func:`path_from_dict`, :func:`dumps_path`.

The format is described in ``docs/paths.md``.  Every problem is an
:class:`~robopt.errors.InputError` naming the file, the field, the value and
what is allowed.
"""

from __future__ import annotations

import json
import os

import numpy as np

from robopt.errors import InputError
from robopt.files import parse_toml
from robopt.validate import MAX_MAGNITUDE, magnitudes

from ._checks import as_float, as_str, as_vector
from .base import Path
from .bezier import Bezier
from .composite import CompositePath
from .curves import Arc, Circle, Ellipse, EllipticalArc, ExpressionPath, Line
from .dxf import path_from_dxf
from .pointfiles import read_text, spline_from_points_file
from .splines import Polyline, SplinePath
from .svg import path_from_svg, read_svg_file

_COMMON = ("type", "name", "frame")

# type -> (required fields, optional fields)
_SCHEMA = {
    "line": (("start", "end"), ()),
    "arc": (("center", "radius", "start_deg", "sweep_deg"), ()),
    "circle": (("center", "radius"), ("start_deg", "sweep_deg")),
    "elliptical_arc": (("center", "axes", "start_deg", "sweep_deg"), ("rotation_deg",)),
    "ellipse": (("center", "axes"), ("start_deg", "sweep_deg", "rotation_deg")),
    "polyline": (("points",), ("closed",)),
    "spline": (("points",), ("closed", "smoothing")),
    "expression": (("x", "y"), ("u_range", "closed")),
    "csv": (("file",), ("scale", "offset", "closed", "smoothing")),
    "json": (("file",), ("scale", "offset", "closed", "smoothing")),
    "svg": ((), ("file", "d", "id", "scale", "offset", "closed", "smoothing", "samples", "curve")),
    "bezier": (("points",), ()),
    "composite": (("segments",), ("closed", "tolerance")),
    "dxf": (("file",), ("layer", "scale", "offset", "reverse", "units", "tolerance", "closed")),
}

#: Segment types allowed in a composite's ``segments`` list.
SEGMENT_KINDS = ("line", "arc", "circle", "elliptical_arc", "ellipse", "bezier")

_CLASSES = {
    "line": Line, "arc": Arc, "circle": Circle, "elliptical_arc": EllipticalArc,
    "ellipse": Ellipse, "polyline": Polyline, "spline": SplinePath, "expression": ExpressionPath,
    "bezier": Bezier,
}

#: Largest ``samples`` accepted for SVG sampling.
MAX_SVG_SAMPLES = 50_000


def load_path(filename, **options):
    """Read a TOML path file.

    Parameters
    ----------
    filename : str or os.PathLike
        At most 5 MB.  Files named in it (``file = ...``) are relative to
        its directory.
    **options
        Passed to :func:`path_from_dict`.

    Returns
    -------
    Path
    """
    name = os.fspath(filename)
    text = read_text(name, source=name)
    data = parse_toml(text, name)
    return path_from_dict(data, source=name, base_dir=os.path.dirname(os.path.abspath(name)), **options)


def path_from_dict(d, *, source=None, base_dir=None, allow_files=True):
    """Build a path from the fields of a path file.

    Parameters
    ----------
    d : dict
        Parsed TOML (or JSON) fields; see ``docs/paths.md``.
    source : str or None
        Named in error messages (the file).
    base_dir : str or None
        Directory for relative ``file`` fields (default: the current one).
    allow_files : bool
        ``False`` refuses ``file`` fields (for input from the network).

    Raises
    ------
    InputError
        Unknown type or keys, missing or malformed fields, unreadable files.
    """
    try:
        return _within_range(_build(d, source, base_dir, allow_files))
    except InputError as exc:
        if exc.source is None:
            raise InputError(exc.field, exc.value, exc.allowed, source) from None
        raise


def _within_range(path):
    """The built path lies within |x|, |y| <= MAX_MAGNITUDE (design length unit): the numbers
    of the file are bounded, but an imported drawing's coordinates times ``scale`` need not be
    (SVG path data takes any finite number), and a path beyond it overflows its arc length."""
    with np.errstate(all="ignore"):
        pts = np.asarray(path.sample(257), dtype=float).reshape(-1, 2)
        breaks = np.asarray(path.breakpoints, dtype=float)[:MAX_CHECKED_BREAKS]
        if breaks.size:  # the segment ends (a sample may step over a far corner)
            pts = np.vstack([pts, np.asarray(path(breaks), dtype=float).reshape(-1, 2)])
        worst = float(np.max(np.abs(pts))) if pts.size else 0.0
    if not (np.all(np.isfinite(pts)) and worst <= MAX_MAGNITUDE):
        raise InputError("path", f"points out to {worst:g}" if np.isfinite(worst) else "non-finite points",
                         f"a path within |x|, |y| <= {MAX_MAGNITUDE:g} (length unit, after scale and "
                         "offset; docs/limits.md)")
    return path


#: Breakpoints (segment ends) checked by _within_range besides the 257 samples.
MAX_CHECKED_BREAKS = 10_000


def _build(d, source, base_dir, allow_files):
    if not isinstance(d, dict):
        raise InputError("path", type(d).__name__, "a table of fields")
    magnitudes(d, "path")  # every number of a path file: finite, |x| <= MAX_MAGNITUDE (docs/limits.md)
    kind = _kind(d)
    required, optional = _SCHEMA[kind]
    _check_keys(d, kind, required, optional)
    common = {k: d[k] for k in ("name", "frame") if k in d}
    fields = {k: d[k] for k in d if k not in _COMMON}
    if kind in _CLASSES:
        return _CLASSES[kind](**fields, **common)
    if kind == "composite":
        return _composite(fields, common)
    if not allow_files and "file" in fields:
        raise InputError("file", fields["file"], "no file references here (send the points instead)")
    extra = _import_options(fields)
    if kind == "svg":
        return _svg(fields, extra, source, base_dir, common)
    if kind == "dxf":
        return _dxf(fields, extra, base_dir, common)
    name = _resolve(fields["file"], base_dir)
    return spline_from_points_file(name, fmt=kind, **extra, **common)


def _kind(d):
    if "type" not in d:
        raise InputError("type", None, "one of " + ", ".join(sorted(_SCHEMA)))
    kind = d["type"]
    key = kind.replace("-", "_").lower() if isinstance(kind, str) else None  # a list is no type
    if key not in _SCHEMA:
        raise InputError("type", kind, "one of " + ", ".join(sorted(_SCHEMA)))
    return key


def _check_keys(d, kind, required, optional, common=_COMMON):
    allowed = set(common) | set(required) | set(optional)
    for key in d:
        if key not in allowed:
            raise InputError(key, d[key], f"a known field for type '{kind}': " + ", ".join(sorted(allowed)))
    for key in required:
        if key not in d:
            raise InputError(key, None, f"required for type '{kind}'")


def _import_options(fields):
    """Validated keyword arguments shared by the csv, json and svg imports."""
    out = {}
    if "scale" in fields:
        out["scale"] = as_float(fields["scale"], "scale", positive=True)
    if "offset" in fields:
        out["offset"] = as_vector(fields["offset"], "offset")
    if "closed" in fields:
        out["closed"] = fields["closed"]
    if "smoothing" in fields:
        out["smoothing"] = fields["smoothing"]
    return out


def _composite(fields, common):
    segs = fields["segments"]
    if not isinstance(segs, list) or not segs:
        raise InputError("segments", segs, "a non-empty list of segment tables")
    built = []
    for i, seg in enumerate(segs):
        field = f"segments[{i}]"
        if not isinstance(seg, dict):
            raise InputError(field, seg, "a table such as {type = \"line\", start = [x, y], end = [x, y]}")
        kind = seg.get("type")
        key = kind.replace("-", "_").lower() if isinstance(kind, str) else kind
        if key not in SEGMENT_KINDS:
            raise InputError(f"{field}.type", kind, "one of " + ", ".join(SEGMENT_KINDS))
        required, optional = _SCHEMA[key]
        try:
            _check_keys(seg, key, required, optional, common=("type",))
            built.append(_CLASSES[key](**{k: v for k, v in seg.items() if k != "type"}))
        except InputError as exc:
            raise InputError(f"{field}.{exc.field}", exc.value, exc.allowed) from None
    extra = {k: fields[k] for k in ("closed", "tolerance") if k in fields}
    return CompositePath(built, **extra, **common)


def _dxf(fields, extra, base_dir, common):
    opts = {k: fields[k] for k in ("layer", "reverse", "units", "tolerance") if k in fields}
    return path_from_dxf(_resolve(fields["file"], base_dir), **extra, **opts, **common)


def _resolve(file, base_dir):
    file = as_str(file, "file", max_len=4096)
    return file if os.path.isabs(file) else os.path.join(base_dir or os.getcwd(), file)


def _svg(fields, extra, source, base_dir, common):
    if ("file" in fields) == ("d" in fields):
        raise InputError("d", fields.get("d"), "exactly one of 'file' (an .svg file) or 'd' (path data)")
    if "id" in fields and "file" not in fields:
        raise InputError("id", fields["id"], "only with 'file'")
    if "samples" in fields:
        n = fields["samples"]
        if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= MAX_SVG_SAMPLES:
            raise InputError("samples", n, f"an integer from 2 to {MAX_SVG_SAMPLES}")
        extra["samples"] = n
    if "curve" in fields:
        extra["curve"] = fields["curve"]
    if "file" in fields:
        element = as_str(fields["id"], "id") if "id" in fields else None
        d = read_svg_file(_resolve(fields["file"], base_dir), element_id=element)
    else:
        d = as_str(fields["d"], "d", max_len=1_000_000)
    return path_from_svg(d, source=source, **extra, **common)


# -- writing --------------------------------------------------------------------------
def _toml_value(v, inline=False):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x, True)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        if v and isinstance(v[0], (list, tuple, dict)) and not inline:
            return "[\n" + "".join(f"  {_toml_value(p)},\n" for p in v) + "]"
        return "[" + ", ".join(_toml_value(x, inline) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps_path(path):
    """TOML text that :func:`path_from_dict` reads back into an equal path.

    Parameters
    ----------
    path : Path
        Any path except file imports, which are written as ``type = "spline"``
        with their points.
    """
    if not isinstance(path, Path):
        raise InputError("path", type(path).__name__, "a robopt.paths Path")
    return "".join(f"{k} = {_toml_value(v)}\n" for k, v in path.to_dict().items())


def save_path(path, filename):
    """Write :func:`dumps_path` to ``filename``."""
    with open(os.fspath(filename), "w", encoding="utf-8") as fh:
        fh.write(dumps_path(path))
