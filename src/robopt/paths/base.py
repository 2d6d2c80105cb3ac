"""The :class:`Path` contract shared by every desired curve.

A path is an immutable planar curve ``p(u) = (x(u), y(u))`` with the
parameter ``u`` in ``[0, 1]``; lengths are in the design file's units (ft in
the thesis).  Subclasses implement ``_point`` and ``_derivative`` on a
validated ``(N,)`` float array; the public methods check the input.
"""

from __future__ import annotations

import abc

import numpy as np

from robopt.errors import InputError

from ._checks import check_frame, check_name

#: Parameter values this far outside [0, 1] are clipped; further out is an error.
U_TOLERANCE = 1e-9


def as_parameter(u, *, field="u"):
    """Return ``u`` as a float array of shape (N,), clipped to [0, 1].

    Parameters
    ----------
    u : float or array_like, shape (N,)
        Parameter values; a scalar becomes shape (1,).

    Raises
    ------
    InputError
        If ``u`` is not 1-D, holds NaN, or lies outside [0, 1] by more than
        :data:`U_TOLERANCE`.
    """
    arr = np.asarray(u, dtype=float)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise InputError(field, f"array of shape {arr.shape}", "a 1-D array of parameter values")
    if arr.size and not (np.all(arr >= -U_TOLERANCE) and np.all(arr <= 1.0 + U_TOLERANCE)):
        bad = arr[~((arr >= -U_TOLERANCE) & (arr <= 1.0 + U_TOLERANCE))][0]
        raise InputError(field, float(bad), "parameter values in [0, 1]")
    return np.clip(arr, 0.0, 1.0)


class Path(abc.ABC):
    """A planar curve ``p(u)``, ``u`` in [0, 1]; immutable.

    Parameters
    ----------
    frame : {'absolute', 'web'}
        ``'web'``: the curve is drawn on the moving fabric and is traced while
        the fabric moves (the planners read this); ``'absolute'``: fixed in
        the robot's frame.
    name : str or None
        A label for reports.
    """

    #: The ``type`` written by :meth:`to_dict` and read by the TOML loader.
    kind = "path"

    def __init__(self, *, frame="absolute", name=None):
        self._set("frame", check_frame(frame))
        self._set("name", check_name(name))

    # -- immutability -------------------------------------------------------
    def _set(self, attr, value):
        object.__setattr__(self, attr, value)

    def __setattr__(self, attr, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __delattr__(self, attr):
        raise AttributeError(f"{type(self).__name__} is immutable")

    # -- what subclasses provide -----------------------------------------------
    @property
    @abc.abstractmethod
    def closed(self) -> bool:
        """True if the curve ends where it starts (``p(0) == p(1)``)."""

    @abc.abstractmethod
    def _point(self, u):
        """Points for a validated (N,) parameter array; returns (N, 2)."""

    @abc.abstractmethod
    def _derivative(self, u, order):
        """``d^order p / du^order`` for validated ``u``; returns (N, 2)."""

    @abc.abstractmethod
    def _fields(self) -> dict:
        """The type-specific fields of :meth:`to_dict`."""

    @property
    def breakpoints(self):
        """Interior parameter values where ``p`` is not analytic, shape (B,).

        Polyline vertices, spline knots and the joins of a composite path; the
        arc-length table adds them to its sample grid so each quadrature
        interval sees a smooth integrand.  At these values ``derivative``
        gives either one-sided limit (``side``).
        """
        return np.empty(0)

    # -- public API ---------------------------------------------------------------
    def point(self, u):
        """Points on the curve.

        Parameters
        ----------
        u : array_like, shape (N,)
            Parameter values in [0, 1].

        Returns
        -------
        ndarray, shape (N, 2)
            ``(x, y)`` in length units.
        """
        return self._point(as_parameter(u))

    def derivative(self, u, order=1, *, side="right"):
        """Derivatives with respect to ``u``.

        Parameters
        ----------
        u : array_like, shape (N,)
            Parameter values in [0, 1].
        order : {1, 2}
            1 gives ``dp/du``, 2 gives ``d2p/du2``.
        side : {'right', 'left'}
            Which one-sided limit to return at a :attr:`breakpoints` value,
            where a derivative may jump: ``'right'`` (the default, the piece
            that starts there) or ``'left'`` (the piece that ends there).
            Elsewhere both are the same.

        Returns
        -------
        ndarray, shape (N, 2)
            In length units (per unit ``u``, per unit ``u`` squared).
        """
        if order not in (1, 2) or isinstance(order, bool):
            raise InputError("order", order, "1 or 2")
        if side not in ("right", "left"):
            raise InputError("side", side, "'right' or 'left'")
        if side == "left":
            return self._derivative_left(as_parameter(u), order)
        return self._derivative(as_parameter(u), order)

    def _derivative_left(self, u, order):
        """Left-hand limits of the derivatives; smooth paths need not override."""
        return self._derivative(u, order)

    def __call__(self, u, order=0):
        """``p(u)`` for ``order=0``, else :meth:`derivative`; shape (N, 2)."""
        return self.point(u) if order == 0 else self.derivative(u, order)

    @property
    def start(self):
        """The first point ``p(0)``, shape (2,)."""
        return self._point(np.zeros(1))[0]

    @property
    def end(self):
        """The last point ``p(1)``, shape (2,)."""
        return self._point(np.ones(1))[0]

    def sample(self, n=201):
        """``n`` points at equal parameter steps, shape (n, 2) (for plots)."""
        return self._point(np.linspace(0.0, 1.0, int(n)))

    def to_dict(self) -> dict:
        """The fields of a TOML path file that rebuild this path."""
        d = {"type": self.kind}
        d.update(self._fields())
        if self.frame != "absolute":
            d["frame"] = self.frame
        if self.name is not None:
            d["name"] = self.name
        return d

    def __repr__(self):
        fields = ", ".join(f"{k}={v!r}" for k, v in self._fields().items() if k != "points")
        return f"{type(self).__name__}({fields})"
