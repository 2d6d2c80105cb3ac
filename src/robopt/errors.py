"""Exceptions a user can act on.

Every input problem is an :class:`InputError` naming where it came from (a file
or an option), the field, the offending value and what is allowed.  The CLI
turns it into a one-line message and exit status 2; the web API into a 4xx.
"""

from __future__ import annotations

import re

_LINK_INDEX = re.compile(r"\blink\[(\d+)\]")


def field_label(field: str) -> str:
    """The field as a person reads it: ``link[0].mass`` -> ``link 1.mass`` (links 1..n)."""
    return _LINK_INDEX.sub(lambda m: f"link {int(m.group(1)) + 1}", str(field))


class RobotError(Exception):
    """Base class of all errors raised by robopt on purpose."""


class InputError(RobotError, ValueError):
    """Bad user input: names the source, the field, the value and what is allowed.

    The message is ``SOURCE: field 'FIELD' = VALUE: ALLOWED`` on one line.
    ``field`` stays the data path (``link[1].cg``, as in the file's tables and
    the web API's error JSON); the message names links 1..n (``link 2.cg``).
    """

    def __init__(self, field: str, value, allowed: str, source: str | None = None, *,
                 label: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed = one_line(allowed)
        self.source = source
        self.label = label or field_label(field)
        where = f"{source}: " if source else ""
        super().__init__(f"{where}field '{self.label}' = {shown_value(value)}: {allowed}")


#: Longest message part kept by :func:`one_line` (a parser's message can quote a whole line).
MAX_MESSAGE = 1000


def one_line(text, limit: int = MAX_MESSAGE) -> str:
    """``text`` on one line (every run of whitespace, newlines included, becomes one space),
    shortened to ``limit`` characters: the form of every message robopt prints."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[:limit - 3] + "..."


def shown_value(value, limit: int = 80) -> str:
    """A short one-line repr of ``value`` (huge integers are not converted to text)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"<an integer of about {int(value.bit_length() * 0.30103)} digits>"
    try:
        shown = repr(value)
    except (ValueError, RecursionError):  # a 5000-digit int, a deeply nested list
        shown = f"<{type(value).__name__}>"
    shown = shown.replace("\n", " ").replace("\r", " ")
    if len(shown) > limit:
        shown = shown[:limit - 3] + "..."
    return shown


class ConvergenceError(RobotError):
    """A solver did not converge; the message says what was tried."""


class InfeasibleError(RobotError):
    """The request cannot be met (unreachable point, torque bound, ...)."""


class NonFiniteError(ConvergenceError):
    """A computed result is not finite (NaN or infinite): nothing is written as JSON.

    ``field`` is the key path of the first non-finite value (``peak.torque[1]``).
    """

    def __init__(self, field: str, value):
        self.field, self.value = field, value
        super().__init__(f"the result is not finite: {field} = {value!r}; no JSON written "
                         "(the inputs are too large for a finite answer: see docs/limits.md)")
