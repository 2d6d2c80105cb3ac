"""A test-only exact line-and-arc composite: a rounded rectangle (robopt.paths.Path).

Four straight sides joined by quarter circles of radius r, traced counter-
clockwise; u proportional to arc length, so |dp/du| = perimeter.  Breakpoints
at the 8 joins (curvature jumps from 0 to 1/r there).  p, p', p'' exact on
each piece; at a join u the piece that starts there is used.  Built from the
existing Line and Arc curve types (their public point/derivative).
"""

import math

import numpy as np

from robopt.paths import Arc, Line, Path


class RoundedRect(Path):
    kind = "rounded_rect_test"

    def __init__(self, center, width, height, radius, **common):
        super().__init__(**common)
        cx, cy = center
        w, h, r = width / 2 - radius, height / 2 - radius, radius
        pieces = [
            Line((cx - w, cy - h - r), (cx + w, cy - h - r)),
            Arc((cx + w, cy - h), r, -90.0, 90.0),
            Line((cx + w + r, cy - h), (cx + w + r, cy + h)),
            Arc((cx + w, cy + h), r, 0.0, 90.0),
            Line((cx + w, cy + h + r), (cx - w, cy + h + r)),
            Arc((cx - w, cy + h), r, 90.0, 90.0),
            Line((cx - w - r, cy + h), (cx - w - r, cy - h)),
            Arc((cx - w, cy - h), r, 180.0, 90.0),
        ]
        lengths = np.array([2 * w, math.pi * r / 2, 2 * h, math.pi * r / 2] * 2)
        self._set("_pieces", pieces)
        self._set("_cuts", np.concatenate([[0.0], np.cumsum(lengths) / lengths.sum()]))
        self._set("_args", (tuple(center), width, height, radius))

    @property
    def closed(self):
        return True

    @property
    def breakpoints(self):
        return self._cuts[1:-1].copy()

    def _locate(self, u):
        k = np.clip(np.searchsorted(self._cuts, u, side="right") - 1, 0, len(self._pieces) - 1)
        a, b = self._cuts[k], self._cuts[k + 1]
        return k, (u - a) / (b - a), 1.0 / (b - a)

    def _eval(self, u, order):
        k, v, g = self._locate(u)
        out = np.empty((u.size, 2))
        for i, piece in enumerate(self._pieces):
            m = k == i
            if np.any(m):
                vals = piece.point(v[m]) if order == 0 else piece.derivative(v[m], order)
                out[m] = vals * (g[m] ** order)[:, None]
        return out

    def _point(self, u):
        return self._eval(u, 0)

    def _derivative(self, u, order):
        return self._eval(u, order)

    def _fields(self):
        c, w, h, r = self._args
        return {"center": list(c), "width": w, "height": h, "radius": r}
