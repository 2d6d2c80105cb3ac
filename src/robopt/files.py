"""Bounded reads of user files and safe parsing of their text (TOML, JSON).

Every loader reads through :func:`read_bytes` / :func:`read_text`: only regular
files are read (a device such as ``/dev/zero``, a pipe or a folder is refused
with a message, before anything is read), and at most ``limit`` bytes are read
whatever ``stat`` says (a file that grows while read is still bounded).

:func:`parse_toml` and :func:`parse_json` check the text before the parser sees
it: brackets nested deeper than :data:`MAX_DEPTH` (the parsers recurse and
would raise ``RecursionError``) and dotted keys of more than
:data:`MAX_KEY_PARTS` parts (slow to parse) are refused at once.  Every problem
is a :class:`robopt.errors.InputError` naming the file.  Limits: docs/limits.md.
"""

from __future__ import annotations

import json
import os
import re
import stat
import tomllib

from .errors import InputError
from .validate import MAX_DEPTH, nesting

#: Default size limit of a file read by a loader (bytes).
MAX_FILE_BYTES = 5 * 1024 * 1024

#: Largest number of parts of a dotted TOML key (``a.b.c`` has 3).
MAX_KEY_PARTS = 32

_CHUNK = 1 << 16

# Strings and comments of TOML (replaced before bracket counting and key checks).
_TOML_SKIP = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*')
_JSON_SKIP = re.compile(r'"(?:[^"\\]|\\.)*"')
_BRACKETS = re.compile(r"[\[\]{}]")
# A run of MAX_KEY_PARTS dotted parts (tried only where a run starts: linear time).
_DOTTED = re.compile(r"(?<![A-Za-z0-9_\-])(?:[A-Za-z0-9_\-]++[ \t]*+\.[ \t]*+){%d,}" % MAX_KEY_PARTS)


def read_bytes(filename, *, limit: int = MAX_FILE_BYTES, field: str = "file",
               source: str | None = None) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; InputError otherwise."""
    name = os.fspath(filename)
    src = source if source is not None else name
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise InputError(field, name, f"cannot be read ({exc.strerror or exc}): must be a readable file", src) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            what = ("a folder" if stat.S_ISDIR(st.st_mode) else
                    "a pipe" if stat.S_ISFIFO(st.st_mode) else
                    "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                    "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise InputError(field, name, f"cannot be read: must be a readable regular file (this is {what})", src)
        if st.st_size > limit:
            raise InputError(field, name, f"is larger than the limit (at most {limit} bytes; it has {st.st_size})", src)
        parts, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(_CHUNK, limit + 1 - total))
            if not chunk:
                break
            parts.append(chunk)
            total += len(chunk)
        if total > limit:
            raise InputError(field, name, f"is larger than the limit (at most {limit} bytes)", src)
        return b"".join(parts)
    except OSError as exc:
        raise InputError(field, name, f"cannot be read ({exc.strerror or exc}): must be a readable file", src) from None
    finally:
        os.close(fd)


def read_text(filename, *, limit: int = MAX_FILE_BYTES, field: str = "file",
              source: str | None = None) -> str:
    """:func:`read_bytes` decoded as UTF-8 (a byte-order mark is dropped)."""
    data = read_bytes(filename, limit=limit, field=field, source=source)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        name = os.fspath(filename)
        raise InputError(field, name, "must be UTF-8 text", source if source is not None else name) from None


def bracket_depth(text: str, skip=_TOML_SKIP) -> int:
    """Deepest nesting of [] and {} in ``text``, strings and comments left out."""
    depth = best = 0
    for m in _BRACKETS.finditer(skip.sub("s", text)):
        if m.group() in "[{":
            depth += 1
            if depth > best:
                best = depth
        else:
            depth = max(0, depth - 1)
    return best


def _check_depth(text, source, skip, max_depth):
    d = bracket_depth(text, skip)
    if d > max_depth:
        raise InputError("file", f"brackets nested {d} deep", f"lists/tables nested at most {max_depth} deep",
                         source)


def parse_toml(text: str, source: str = "<toml>", *, max_depth: int = MAX_DEPTH) -> dict:
    """Parse TOML text safely; InputError (naming ``source``) for any problem."""
    _check_depth(text, source, _TOML_SKIP, max_depth)
    if _DOTTED.search(_TOML_SKIP.sub("s", text)):
        raise InputError("file", "a dotted key", f"keys of at most {MAX_KEY_PARTS} dotted parts", source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("toml", str(exc), "must be valid TOML", source) from None
    except (ValueError, RecursionError, MemoryError) as exc:  # e.g. an integer over 4300 digits
        raise InputError("toml", _first_line(exc), "must be valid TOML within robopt's limits", source) from None
    nesting(data, "file", source, max_depth=max_depth)
    return data


def parse_json(text: str, source: str = "<json>", *, max_depth: int = MAX_DEPTH):
    """Parse JSON text safely (NaN/Infinity refused); InputError naming ``source``."""
    _check_depth(text, source, _JSON_SKIP, max_depth)

    def _constant(name):
        raise InputError("json", name, "must be valid JSON (NaN and Infinity are not numbers)", source)

    try:
        data = json.loads(text, parse_constant=_constant)
    except InputError:
        raise
    except (ValueError, RecursionError, MemoryError) as exc:
        raise InputError("json", _first_line(exc), "must be valid JSON within robopt's limits", source) from None
    nesting(data, "file", source, max_depth=max_depth)
    return data


def read_toml(filename, *, limit: int = MAX_FILE_BYTES, source: str | None = None) -> dict:
    """A TOML file, bounded and parsed safely."""
    name = os.fspath(filename)
    return parse_toml(read_text(name, limit=limit, source=source), source if source is not None else name)


def read_json(filename, *, limit: int = MAX_FILE_BYTES, source: str | None = None):
    """A JSON file, bounded and parsed safely."""
    name = os.fspath(filename)
    return parse_json(read_text(name, limit=limit, source=source), source if source is not None else name)


def _first_line(exc) -> str:
    text = str(exc).strip().splitlines()
    return text[0][:120] if text else type(exc).__name__
