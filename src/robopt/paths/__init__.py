"""Desired curves for path generation: shapes, imports, arc length.

Every curve is an immutable :class:`Path` ``p(u)``, ``u`` in [0, 1], with
``point(u) -> (N, 2)`` and analytic ``derivative(u, order) -> (N, 2)``.
:class:`CompositePath` joins exact segments (lines, arcs, Béziers) end to
end; SVG and DXF drawings become one (:func:`path_from_svg`,
:func:`path_from_dxf`).
Lengths are in the design file's units (ft in the thesis); angles in files
and constructor arguments are degrees (``*_deg``).

:class:`ArcLengthTable` and :func:`resample_equal_arc` implement the
thesis's equal-arc-length matching (§4.2.1, steps i-iii) and give ``p(s)``,
``p'(s)``, ``p''(s)`` exactly along the path.  :func:`load_path` reads the
TOML path files described in ``docs/paths.md``.
"""

from ._checks import MAX_FILE_BYTES, MAX_POINTS
from .arclength import ArcLengthTable, resample_equal_arc
from .base import Path
from .bezier import Bezier
from .composite import CompositePath
from .curves import Arc, Circle, Ellipse, EllipticalArc, ExpressionPath, Line
from .expression import CompiledExpression, compile_expression
from .io import dumps_path, load_path, path_from_dict, save_path
from .pointfiles import (
    points_from_csv_text,
    points_from_json_data,
    points_from_json_text,
    read_points,
    spline_from_points_file,
    write_points_csv,
    write_points_json,
)
from .piece import PathPiece
from .splines import Polyline, SplinePath
from .dxf import path_from_dxf, read_dxf
from .svg import (composite_from_svg, parse_svg_path, path_from_svg, read_svg_file, svg_document_paths,
                  svg_path_points)

__all__ = [
    "Path",
    "Line",
    "Arc",
    "Circle",
    "EllipticalArc",
    "Ellipse",
    "ExpressionPath",
    "Bezier",
    "CompositePath",
    "composite_from_svg",
    "path_from_dxf",
    "read_dxf",
    "Polyline",
    "PathPiece",
    "SplinePath",
    "ArcLengthTable",
    "resample_equal_arc",
    "compile_expression",
    "CompiledExpression",
    "load_path",
    "path_from_dict",
    "dumps_path",
    "save_path",
    "read_points",
    "points_from_csv_text",
    "points_from_json_text",
    "points_from_json_data",
    "spline_from_points_file",
    "write_points_csv",
    "write_points_json",
    "parse_svg_path",
    "svg_path_points",
    "path_from_svg",
    "read_svg_file",
    "svg_document_paths",
    "MAX_POINTS",
    "MAX_FILE_BYTES",
]
