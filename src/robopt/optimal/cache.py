"""A cache of built solvers keyed by what defines them (arm, path, grid, options)."""

from __future__ import annotations

import json
import time
from collections import OrderedDict

import numpy as np


def arm_key(arm) -> tuple:
    """What defines an arm's dynamics: lengths, mass coefficients, first moments,
    gravity and loads (not its name or initial angles)."""
    return (tuple(np.asarray(arm.lengths, dtype=float).tolist()),
            tuple(np.asarray(arm.mass_coeffs, dtype=float).ravel().tolist()),
            tuple(np.asarray(arm.first_moments, dtype=float).tolist()),
            tuple(float(g) for g in arm.gravity), tuple(float(f) for f in arm.load_force),
            float(arm.load_torque))


def path_key(path) -> tuple:
    """What defines a path: its type and its file fields (``to_dict``); a path
    that cannot be written is keyed by identity (never shared)."""
    try:
        text = json.dumps(path.to_dict(), sort_keys=True, default=repr)
    except Exception:  # noqa: BLE001 - an unusual Path: never share its solver
        text = f"id {id(path)}"
    return (type(path).__name__, text)


class SolverCache:
    """Least-recently-used store of built solvers.

    ``get(key, build)`` returns ``(value, seconds)``: the cached value and 0.0,
    or ``build()`` and the time it took (then stored; the oldest entry is
    dropped beyond ``maxsize``).
    """

    def __init__(self, maxsize: int = 16):
        self.maxsize = int(maxsize)
        self._items: OrderedDict = OrderedDict()

    def get(self, key, build):
        if key in self._items:
            self._items.move_to_end(key)
            return self._items[key], 0.0
        t0 = time.perf_counter()
        value = build()
        seconds = time.perf_counter() - t0
        self._items[key] = value
        while len(self._items) > self.maxsize:
            self._items.popitem(last=False)
        return value, seconds

    def __contains__(self, key):
        return key in self._items

    def __len__(self):
        return len(self._items)

    def clear(self):
        self._items.clear()


__all__ = ["SolverCache", "arm_key", "path_key"]
