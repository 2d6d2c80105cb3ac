"""Exceptions a user can act on.

Every input problem is an :class:`InputError` naming where it came from (a file
or an option), the field, the offending value and what is allowed.  The CLI
turns it into a one-line message and exit status 2; the web API into a 4xx.
"""

from __future__ import annotations


class RobotError(Exception):
    """Base class of all errors raised by robopt on purpose."""


class InputError(RobotError, ValueError):
    """Bad user input: names the source, the field, the value and what is allowed."""

    def __init__(self, field: str, value, allowed: str, source: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.source = source
        where = f"{source}: " if source else ""
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{where}field '{field}' = {shown}: {allowed}")


class ConvergenceError(RobotError):
    """A solver did not converge; the message says what was tried."""


class InfeasibleError(RobotError):
    """The request cannot be met (unreachable point, torque bound, ...)."""
