"""The project store: an embedded SQLite database of designs, paths, scenarios,
runs and their results, with history (SPEC §5, the CAD loop).

One file (default ``robopt.db`` in the current directory, or ``$ROBOPT_STORE``).
Designs, paths and scenarios are versioned by name: saving under an existing
name with different content adds version k + 1 and keeps the old ones (saving
identical content again returns the existing version).  A run is inserted with
status ``running``; its result, CPU times per phase and summary are written in
one transaction that also marks it ``done`` — so a killed process leaves either
a complete ``done`` run or a ``running`` one without results, never a half one.

Concurrency: WAL journal, ``BEGIN IMMEDIATE`` for every write, a busy timeout
(default 30 s), so several processes (CLI runs, a web server) share one file.

Blobs are JSON; text up to ``COMPRESS_OVER`` bytes is stored as TEXT (readable
with ``sqlite3`` and ``json_extract``), larger ones as zlib-compressed BLOBs.
Timestamps are UTC ISO 8601 (``2025-01-31T12:00:00.123456+00:00``).

Schema version in ``PRAGMA user_version``; :data:`MIGRATIONS` upgrades older
files in place (in one transaction) when they are opened.
"""

from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import json
import math
import os
import socket
import sqlite3
import threading
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import InputError, RobotError
from .model import motor_names  # noqa: F401 - motor_names: public here too (reports import it)

SCHEMA_VERSION = 3
DEFAULT_FILE = "robopt.db"
ENV_VAR = "ROBOPT_STORE"
COMPRESS_OVER = 4096
# "done": finished with a usable result; "not converged" / "infeasible": finished,
# the result stored, but the solver did not converge / the motion violates a bound
# (the command exits 1); "failed": an error, no (or a partial) result; "abandoned": a run
# whose process is gone (Store.abandon_stale).
STATUSES = ("running", "done", "not converged", "infeasible", "failed", "abandoned")
FINISHED = ("done", "not converged", "infeasible")
TIMEOUT_ENV_VAR = "ROBOPT_STORE_TIMEOUT"  # seconds to wait for a locked store (default 30)
DEFAULT_TIMEOUT = 30.0
MAX_ID = 2 ** 63 - 1  # the largest SQLite INTEGER: ids and limits beyond it are refused
ENTITY_TABLES = {"design": "designs", "path": "paths", "scenario": "scenarios"}


class StoreError(RobotError):
    """The store file cannot be used (newer schema, not a database, a run not running, ...)."""


# --------------------------------------------------------------------------- schema
SCHEMA_V1 = """
CREATE TABLE designs (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL, version INTEGER NOT NULL,
    created TEXT NOT NULL, digest TEXT NOT NULL, data NOT NULL,
    UNIQUE (name, version));
CREATE TABLE paths (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL, version INTEGER NOT NULL,
    created TEXT NOT NULL, digest TEXT NOT NULL, data NOT NULL,
    UNIQUE (name, version));
CREATE TABLE runs (
    id INTEGER PRIMARY KEY, kind TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed')),
    design_id INTEGER REFERENCES designs (id), path_id INTEGER REFERENCES paths (id),
    params TEXT, created TEXT NOT NULL, finished TEXT, message TEXT, summary TEXT,
    host TEXT, pid INTEGER);
CREATE TABLE results (
    run_id INTEGER PRIMARY KEY REFERENCES runs (id) ON DELETE CASCADE,
    size INTEGER NOT NULL, data NOT NULL);
CREATE INDEX runs_kind ON runs (kind, id);
"""

# version 1 -> 2: scenarios (named, versioned bundles of run settings), the CPU
# time of each phase of a run, a free label per run.
MIGRATE_1_2 = """
CREATE TABLE scenarios (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL, version INTEGER NOT NULL,
    created TEXT NOT NULL, digest TEXT NOT NULL, data NOT NULL,
    UNIQUE (name, version));
ALTER TABLE runs ADD COLUMN scenario_id INTEGER REFERENCES scenarios (id);
ALTER TABLE runs ADD COLUMN cpu TEXT;
ALTER TABLE runs ADD COLUMN label TEXT;
CREATE INDEX runs_status ON runs (status, id);
"""



def migrate_2_3(c) -> None:
    """Version 2 -> 3: run statuses are checked in Python (:data:`STATUSES`), not by a CHECK
    constraint, so new statuses (``abandoned``, ...) need no table rebuild.  Removing a CHECK
    constraint by editing the schema text is the procedure SQLite documents for it
    (sqlite.org/lang_altertable.html, "making other kinds of table schema changes")."""
    old = "CHECK (status IN ('running', 'done', 'failed'))"
    sv = c.execute("PRAGMA schema_version").fetchone()[0]
    c.execute("PRAGMA writable_schema = ON")
    c.execute("UPDATE sqlite_master SET sql = replace(sql, ?, '') WHERE type = 'table' AND name = 'runs'",
              (old,))
    c.execute(f"PRAGMA schema_version = {sv + 1}")
    c.execute("PRAGMA writable_schema = OFF")


MIGRATIONS = {1: MIGRATE_1_2, 2: migrate_2_3}  # from version k to k + 1 (SQL text or a function)


def create_schema_v1(conn: sqlite3.Connection) -> None:
    """Create the version-1 schema (kept to build and test migrations)."""
    conn.executescript("BEGIN;" + SCHEMA_V1 + "PRAGMA user_version = 1; COMMIT;")


# --------------------------------------------------------------------------- helpers
def now() -> str:
    """UTC time, ISO 8601 with offset."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="microseconds")


def plain(obj):
    """JSON-ready copy: numpy to lists, NaN/inf to None, tuples to lists."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj) -> str:
    return json.dumps(plain(obj), allow_nan=False, separators=(",", ":"), sort_keys=False)


def encode(obj):
    """JSON text, or zlib-compressed bytes when longer than COMPRESS_OVER."""
    text = dumps(obj)
    if len(text) > COMPRESS_OVER:
        return sqlite3.Binary(zlib.compress(text.encode("utf-8"), 6))
    return text


def decode(value):
    if value is None:
        return None
    if isinstance(value, (bytes, bytearray, memoryview)):
        value = zlib.decompress(bytes(value)).decode("utf-8")
    return json.loads(value)


def default_path() -> str:
    return os.environ.get(ENV_VAR) or DEFAULT_FILE


def default_timeout() -> float:
    """Seconds to wait for a locked store: ``$ROBOPT_STORE_TIMEOUT`` or 30."""
    text = os.environ.get(TIMEOUT_ENV_VAR)
    if not text:
        return DEFAULT_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and 0 <= value <= 86_400):
        raise InputError(TIMEOUT_ENV_VAR, text, "must be a number of seconds in [0, 86400]", "environment")
    return value


def write_fallback(record: dict, kind: str, reason: str, folder: str | os.PathLike | None = None) -> Path:
    """Write a run that could not be stored to ``robopt-unsaved-KIND-UTC-PID.json`` (in
    ``folder``, else the current folder, else the temporary folder); returns the file.

    The JSON holds ``kind``, ``reason`` and the record's fields (design, path, params,
    result, cpu, summary); non-finite numbers become null."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in str(kind))[:40] or "run"
    name = f"robopt-unsaved-{safe}-{stamp}-{os.getpid()}.json"
    text = dumps({"kind": kind, "reason": reason, "saved": now(), **record}) + "\n"
    import tempfile
    last = None
    for d in ([folder] if folder is not None else []) + [os.getcwd(), tempfile.gettempdir()]:
        target = Path(d) / name
        try:
            tmp = target.with_suffix(".json.tmp")
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(target)
            return target
        except OSError as exc:
            last = exc
    raise StoreError(f"the run could not be stored nor written to a fallback file ({last})")


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------- store
class Store:
    """A project store file.  ``Store(path=None)``: ``$ROBOPT_STORE`` or ./robopt.db.

    Usable as a context manager; one Store may be shared by threads (a lock
    serialises its connection); processes each open their own.
    """

    def __init__(self, path: str | os.PathLike | None = None, *, timeout: float | None = None,
                 create: bool = True):
        if timeout is None:
            timeout = default_timeout()
        self.path = Path(path if path is not None else default_path())
        if not create and not self.path.exists():
            raise InputError("store", str(self.path), "no such store file (run something first, "
                             "or pass --store PATH)", "store")
        if self.path.parent and not self.path.parent.exists():
            raise InputError("store", str(self.path), "its folder does not exist", "store")
        self._lock = threading.RLock()
        self.timeout = timeout
        self.conn = None
        try:
            self.conn = sqlite3.connect(str(self.path), timeout=timeout, isolation_level=None,
                                        check_same_thread=False)
            self.conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
            mode = self.conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            self.journal_mode = mode
            self.conn.execute("PRAGMA synchronous = FULL")
            self.conn.execute("PRAGMA foreign_keys = ON")
            self.conn.row_factory = sqlite3.Row
            self._upgrade()
        except sqlite3.Error as exc:
            if self.conn is not None:
                self.conn.close()
            raise self.fault(exc) from None
        except StoreError:
            self.conn.close()
            raise
        #: ids of the runs found stale (process gone) and marked 'abandoned' on open
        self.abandoned = self._abandon_on_open()

    def fault(self, exc: BaseException) -> StoreError:
        """A one-line StoreError saying what is wrong with the store file (locked, read-only,
        damaged) for an sqlite3 error."""
        text = str(exc)
        low = text.lower()
        if "locked" in low or "busy" in low:
            why = (f"the store is locked by another process (waited {self.timeout:g} s; "
                   f"raise ${TIMEOUT_ENV_VAR})")
        elif "readonly" in low or "read-only" in low:
            why = "the store file (or its folder) is read-only"
        elif "unable to open" in low:
            why = "the store file cannot be opened (its folder is missing or not writable)"
        elif isinstance(exc, sqlite3.DatabaseError) and not isinstance(exc, sqlite3.OperationalError):
            why = f"the store file is damaged or not a robopt store ({text})"
        else:
            why = f"the store cannot be used ({text})"
        return StoreError(f"{self.path}: {why}")

    def _abandon_on_open(self) -> list[int]:
        try:
            return self.abandon_stale()
        except (sqlite3.Error, StoreError):  # a read-only or busy store: leave them for later
            return []

    # -- plumbing ------------------------------------------------------------
    def close(self) -> None:
        with self._lock:
            if self.conn is not None:
                self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @contextmanager
    def _tx(self):
        """One write transaction (BEGIN IMMEDIATE: takes the write lock up front)."""
        with self._lock:
            self.conn.execute("BEGIN IMMEDIATE")
            try:
                yield self.conn
            except BaseException:
                self.conn.execute("ROLLBACK")
                raise
            self.conn.execute("COMMIT")

    @property
    def schema_version(self) -> int:
        return self.conn.execute("PRAGMA user_version").fetchone()[0]

    def _upgrade(self) -> None:
        with self._tx() as c:
            v = c.execute("PRAGMA user_version").fetchone()[0]
            if v > SCHEMA_VERSION:
                raise StoreError(f"{self.path}: schema version {v} is newer than this robopt "
                                 f"({SCHEMA_VERSION}); upgrade robopt")
            if v == 0:
                if c.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]:
                    raise StoreError(f"{self.path}: an SQLite file that is not a robopt store")
                for stmt in _statements(SCHEMA_V1):
                    c.execute(stmt)
                v = 1
            while v < SCHEMA_VERSION:
                step = MIGRATIONS[v]
                if callable(step):
                    step(c)
                else:
                    for stmt in _statements(step):
                        c.execute(stmt)
                v += 1
                c.execute(f"PRAGMA user_version = {v}")

    # -- versioned entities ------------------------------------------------------
    def _save_entity(self, table: str, name: str, data: dict) -> int:
        if not isinstance(name, str) or not name.strip():
            raise InputError("name", name, "must be a non-empty string", "store")
        text = dumps(data)
        dig = _digest(text)
        with self._tx() as c:
            row = c.execute(f"SELECT id, digest FROM {table} WHERE name = ? "
                            "ORDER BY version DESC LIMIT 1", (name,)).fetchone()
            if row is not None and row["digest"] == dig:
                return int(row["id"])
            version = c.execute(f"SELECT coalesce(max(version), 0) + 1 FROM {table} WHERE name = ?",
                                (name,)).fetchone()[0]
            cur = c.execute(f"INSERT INTO {table} (name, version, created, digest, data) "
                            "VALUES (?, ?, ?, ?, ?)", (name, version, now(), dig, encode(data)))
            return int(cur.lastrowid)

    def save_design(self, name: str, data: dict) -> int:
        """Save a design dict (e.g. model.arm_to_dict); returns its id (a new version if changed)."""
        return self._save_entity("designs", name, data)

    def save_path(self, name: str, data: dict) -> int:
        """Save a desired path (e.g. the TOML table of a path file); returns its id."""
        return self._save_entity("paths", name, data)

    def save_scenario(self, name: str, data: dict) -> int:
        """Save a scenario (a named bundle of run settings); returns its id."""
        return self._save_entity("scenarios", name, data)

    def _get_entity(self, kind: str, key, version: int | None = None) -> dict:
        table = ENTITY_TABLES[kind]
        if isinstance(key, int) and not isinstance(key, bool) and not 1 <= key <= MAX_ID:
            raise InputError(f"{kind}_id", key, f"must be an integer from 1 to {MAX_ID}", "store")
        with self._lock:
            if isinstance(key, int):
                row = self.conn.execute(f"SELECT * FROM {table} WHERE id = ?", (key,)).fetchone()
            elif version is None:
                row = self.conn.execute(f"SELECT * FROM {table} WHERE name = ? ORDER BY version DESC "
                                        "LIMIT 1", (key,)).fetchone()
            else:
                row = self.conn.execute(f"SELECT * FROM {table} WHERE name = ? AND version = ?",
                                        (key, version)).fetchone()
        if row is None:
            raise InputError(kind, key if version is None else f"{key} v{version}",
                             f"no such {kind} in {self.path}", "store")
        return {"id": row["id"], "name": row["name"], "version": row["version"],
                "created": row["created"], "data": decode(row["data"])}

    def get_design(self, key, version: int | None = None) -> dict:
        """By id (int) or by name (latest version, or ``version``): {id, name, version, created, data}."""
        return self._get_entity("design", key, version)

    def get_path(self, key, version: int | None = None) -> dict:
        return self._get_entity("path", key, version)

    def get_scenario(self, key, version: int | None = None) -> dict:
        return self._get_entity("scenario", key, version)

    def history(self, kind: str, name: str) -> list[dict]:
        """All versions of a design/path/scenario, oldest first (without data)."""
        if kind not in ENTITY_TABLES:
            raise InputError("kind", kind, "must be design, path or scenario", "store")
        with self._lock:
            rows = self.conn.execute(f"SELECT id, name, version, created FROM {ENTITY_TABLES[kind]} "
                                     "WHERE name = ? ORDER BY version", (name,)).fetchall()
        return [dict(r) for r in rows]

    def names(self, kind: str) -> list[dict]:
        """Every name of a kind with its latest version."""
        if kind not in ENTITY_TABLES:
            raise InputError("kind", kind, "must be design, path or scenario", "store")
        with self._lock:
            rows = self.conn.execute(f"SELECT name, max(version) AS version, max(created) AS updated "
                                     f"FROM {ENTITY_TABLES[kind]} GROUP BY name ORDER BY name").fetchall()
        return [dict(r) for r in rows]

    def refs(self, kind: str, name: str) -> list[int]:
        """Ids of the runs that refer to any version of a design/path/scenario name."""
        if kind not in ENTITY_TABLES:
            raise InputError("kind", kind, "must be design, path or scenario", "store")
        with self._lock:
            rows = self.conn.execute(f"SELECT r.id FROM runs r JOIN {ENTITY_TABLES[kind]} e "
                                     f"ON e.id = r.{kind}_id WHERE e.name = ? ORDER BY r.id",
                                     (name,)).fetchall()
        return [int(r[0]) for r in rows]

    def rename(self, kind: str, old: str, new: str) -> int:
        """Give every version of a design/path/scenario name ``old`` the name ``new`` (versions,
        ids and the runs that refer to them are kept).  Refused (InputError) if ``old`` does not
        exist or ``new`` is already taken.  Returns the number of versions renamed."""
        if kind not in ENTITY_TABLES:
            raise InputError("kind", kind, "must be design, path or scenario", "store")
        if not isinstance(new, str) or not new.strip():
            raise InputError("new_name", new, "must be a non-empty string", "store")
        table = ENTITY_TABLES[kind]
        with self._tx() as c:
            if c.execute(f"SELECT 1 FROM {table} WHERE name = ?", (new,)).fetchone() is not None:
                raise InputError("new_name", new, f"is taken: a {kind} of that name exists "
                                 "(choose another, or delete it first)", "store")
            n = c.execute(f"UPDATE {table} SET name = ? WHERE name = ?", (new, old)).rowcount
            if n == 0:
                raise InputError(kind, old, f"no such {kind} in {self.path}", "store")
        return int(n)

    def delete_name(self, kind: str, name: str) -> int:
        """Delete every version of a design/path/scenario name.  Refused (InputError, nothing
        deleted) while a run refers to one of its versions — delete those runs first, so no run
        loses its inputs.  Returns the number of versions deleted."""
        if kind not in ENTITY_TABLES:
            raise InputError("kind", kind, "must be design, path or scenario", "store")
        table = ENTITY_TABLES[kind]
        with self._tx() as c:
            used = [int(r[0]) for r in c.execute(
                f"SELECT r.id FROM runs r JOIN {table} e ON e.id = r.{kind}_id WHERE e.name = ? "
                "ORDER BY r.id", (name,)).fetchall()]
            if used:
                shown = ", ".join(str(i) for i in used[:10]) + (", ..." if len(used) > 10 else "")
                raise InputError(kind, name, f"is used by {len(used)} run(s) ({shown}): delete those "
                                 "runs first", "store")
            n = c.execute(f"DELETE FROM {table} WHERE name = ?", (name,)).rowcount
            if n == 0:
                raise InputError(kind, name, f"no such {kind} in {self.path}", "store")
        return int(n)

    # -- runs ------------------------------------------------------------------
    def start_run(self, kind: str, design_id: int | None = None, path_id: int | None = None,
                  params: dict | None = None, *, scenario_id: int | None = None,
                  label: str | None = None) -> int:
        """Insert a run with status 'running' (committed at once); returns its id."""
        if not isinstance(kind, str) or not kind:
            raise InputError("kind", kind, "must be a non-empty string", "store")
        with self._tx() as c:
            for col, ref in (("design", design_id), ("path", path_id), ("scenario", scenario_id)):
                if ref is not None and (isinstance(ref, bool) or not isinstance(ref, int)
                                        or not 1 <= ref <= MAX_ID):
                    raise InputError(f"{col}_id", ref, f"must be an integer from 1 to {MAX_ID}", "store")
                if ref is not None and c.execute(f"SELECT 1 FROM {ENTITY_TABLES[col]} WHERE id = ?",
                                                 (ref,)).fetchone() is None:
                    raise InputError(f"{col}_id", ref, f"no such {col} in {self.path}", "store")
            cur = c.execute("INSERT INTO runs (kind, status, design_id, path_id, scenario_id, params, "
                            "created, host, pid, label) VALUES (?, 'running', ?, ?, ?, ?, ?, ?, ?, ?)",
                            (kind, design_id, path_id, scenario_id, dumps(params or {}), now(),
                             socket.gethostname(), os.getpid(), label))
            return int(cur.lastrowid)

    def _put_result(self, c, run_id: int, result: dict) -> None:
        blob = encode(result)
        c.execute("INSERT OR REPLACE INTO results (run_id, size, data) VALUES (?, ?, ?)",
                  (run_id, len(blob), blob))

    def _mark(self, c, run_id: int, status: str, *, cpu=None, summary=None, message=None) -> None:
        if status not in STATUSES:
            raise InputError("status", status, f"must be one of {', '.join(STATUSES)}", "store")
        cur = c.execute("UPDATE runs SET status = ?, finished = ?, cpu = coalesce(?, cpu), "
                        "summary = coalesce(?, summary), message = ? WHERE id = ? AND status = 'running'",
                        (status, now(), None if cpu is None else dumps(cpu),
                         None if summary is None else dumps(summary), message, run_id))
        if cur.rowcount != 1:
            row = c.execute("SELECT status FROM runs WHERE id = ?", (run_id,)).fetchone()
            if row is None:
                raise InputError("run", run_id, f"no such run in {self.path}", "store")
            raise StoreError(f"run {run_id} is already {row['status']}")

    def finish_run(self, run_id: int, result: dict, cpu: dict | None = None,
                   summary: dict | None = None, message: str | None = None,
                   status: str | None = None) -> str:
        """Write the result, CPU seconds per phase and summary, and mark the run finished
        — atomically.  ``status``: 'done', 'not converged' or 'infeasible'; by default
        :func:`outcome_status` reads it from the result and summary.  Returns the status."""
        if status is None:
            status = outcome_status(result, summary)
        if status not in FINISHED:
            raise InputError("status", status, f"must be one of {', '.join(FINISHED)}", "store")
        with self._tx() as c:
            self._put_result(c, run_id, result)
            self._mark(c, run_id, status, cpu=cpu or {}, summary=summary or {}, message=message)
        return status

    def fail_run(self, run_id: int, message: str, cpu: dict | None = None,
                 result: dict | None = None) -> None:
        """Mark a running run 'failed' with a message (and a partial result if any)."""
        with self._tx() as c:
            if result is not None:
                self._put_result(c, run_id, result)
            self._mark(c, run_id, "failed", cpu=cpu, message=str(message))

    @contextmanager
    def run(self, kind: str, design_id=None, path_id=None, params=None, **kw):
        """``with store.run(...) as r: ... r.finish(result, cpu, summary)`` — an exception fails it."""
        run_id = self.start_run(kind, design_id, path_id, params, **kw)
        handle = _RunHandle(self, run_id)
        try:
            yield handle
        except BaseException as exc:
            if not handle.closed:
                self.fail_run(run_id, f"{type(exc).__name__}: {exc}")
            raise
        if not handle.closed:
            self.fail_run(run_id, "ended without a result")

    def _record(self, row, result=None, with_result=False) -> dict:
        rec = {"id": row["id"], "kind": row["kind"], "status": row["status"], "label": row["label"],
               "created": row["created"], "finished": row["finished"], "message": row["message"],
               "design_id": row["design_id"], "path_id": row["path_id"],
               "scenario_id": row["scenario_id"],
               "design": _ref(row, "d"), "path": _ref(row, "p"), "scenario": _ref(row, "s"),
               "params": decode(row["params"]) or {}, "cpu": decode(row["cpu"]) or {},
               "summary": decode(row["summary"]) or {}, "host": row["host"], "pid": row["pid"],
               "result_bytes": row["size"]}
        if with_result:
            rec["result"] = result
        return rec

    _SELECT = ("SELECT r.*, res.size AS size, d.name AS d_name, d.version AS d_version, "
               "p.name AS p_name, p.version AS p_version, s.name AS s_name, s.version AS s_version "
               "FROM runs r LEFT JOIN results res ON res.run_id = r.id "
               "LEFT JOIN designs d ON d.id = r.design_id LEFT JOIN paths p ON p.id = r.path_id "
               "LEFT JOIN scenarios s ON s.id = r.scenario_id ")

    def get_run(self, run_id, *, with_result: bool = True) -> dict:
        """The run record (dict) with its decoded ``result``; InputError if unknown."""
        rid = _run_id(run_id)
        with self._lock:
            # one read transaction: the run and its result are a consistent snapshot
            self.conn.execute("BEGIN")
            try:
                row = self.conn.execute(self._SELECT + "WHERE r.id = ?", (rid,)).fetchone()
                res = None
                if row is not None and with_result:
                    r = self.conn.execute("SELECT data FROM results WHERE run_id = ?", (rid,)).fetchone()
                    res = decode(r["data"]) if r is not None else None
            finally:
                self.conn.execute("COMMIT")
        if row is None:
            raise InputError("run", run_id, f"no such run in {self.path}", "store")
        rec = self._record(row, res, with_result)
        if with_result and rec["design_id"] is not None:
            rec["design"]["data"] = self.get_design(rec["design_id"])["data"]
        if with_result and rec["path_id"] is not None:
            rec["path"]["data"] = self.get_path(rec["path_id"])["data"]
        return rec

    def list_runs(self, kind: str | None = None, *, status: str | None = None,
                  limit: int = 50, design: str | None = None) -> list[dict]:
        """Newest first, without results."""
        where, args = [], []
        if kind:
            where.append("r.kind = ?")
            args.append(kind)
        if status:
            if status not in STATUSES:
                raise InputError("status", status, f"must be one of {', '.join(STATUSES)}", "store")
            where.append("r.status = ?")
            args.append(status)
        if design:
            where.append("d.name = ?")
            args.append(design)
        if isinstance(limit, bool) or not isinstance(limit, int) or not 1 <= limit <= MAX_ID:
            raise InputError("limit", limit, f"must be an integer from 1 to {MAX_ID}", "store")
        sql = self._SELECT + (("WHERE " + " AND ".join(where) + " ") if where else "") + \
            "ORDER BY r.id DESC LIMIT ?"
        with self._lock:
            rows = self.conn.execute(sql, (*args, limit)).fetchall()
        return [self._record(r) for r in rows]

    def compare(self, ids) -> dict:
        """Side by side: per field (params, cpu, summary, design data), the value in each run.

        Returns {"runs": [records], "fields": {name: [v_run1, v_run2, ...]},
        "differ": [names whose values are not all equal]}.
        """
        ids = [_run_id(i) for i in ids]
        if len(ids) < 2:
            raise InputError("runs", ids, "compare needs at least two run ids", "store")
        recs = [self.get_run(i, with_result=False) for i in ids]
        flat = []
        for rid, rec in zip(ids, recs):
            f = {"kind": rec["kind"], "status": rec["status"],
                 "design": _label(rec["design"]), "path": _label(rec["path"])}
            for part in ("params", "cpu", "summary"):
                f.update(_flatten(rec[part], part))
            if rec["design_id"] is not None:
                f.update(_flatten(self.get_design(rec["design_id"])["data"], "design"))
            flat.append(f)
        names = []
        for f in flat:
            names += [k for k in f if k not in names]
        fields = {k: [f.get(k) for f in flat] for k in names}
        differ = [k for k, vals in fields.items() if any(v != vals[0] for v in vals[1:])]
        return {"runs": recs, "fields": fields, "differ": differ}

    def export(self, run_id, out_dir) -> list[Path]:
        """Write run.json (record + result) and CSV tables of the result's series; returns the files."""
        rec = self.get_run(run_id)
        return export_record(rec, out_dir)

    def delete_run(self, run_id) -> None:
        rid = _run_id(run_id)
        with self._tx() as c:
            if c.execute("DELETE FROM runs WHERE id = ?", (rid,)).rowcount != 1:
                raise InputError("run", run_id, f"no such run in {self.path}", "store")

    def stale_runs(self) -> list[int]:
        """Runs still 'running' whose process (on this host) is gone — e.g. killed."""
        host = socket.gethostname()
        out = []
        for r in self.list_runs(status="running", limit=10_000):
            if r["host"] == host and r["pid"] and not _alive(r["pid"]):
                out.append(r["id"])
        return out

    def abandon_stale(self) -> list[int]:
        """Mark the stale runs 'abandoned' (their process is gone); returns their ids.

        Called when a store is opened (``Store.abandoned`` lists what it marked)."""
        ids = self.stale_runs()
        for rid in ids:
            try:
                with self._tx() as c:
                    self._mark(c, rid, "abandoned",
                               message="abandoned: the process running it is gone (killed or crashed)")
            except StoreError:
                pass
        return ids


class _RunHandle:
    def __init__(self, store: Store, run_id: int):
        self.store, self.id, self.closed = store, run_id, False

    def finish(self, result, cpu=None, summary=None, message=None, status=None):
        self.status = self.store.finish_run(self.id, result, cpu, summary, message, status)
        self.closed = True

    def fail(self, message, cpu=None, result=None):
        self.store.fail_run(self.id, message, cpu, result)
        self.closed = True


# --------------------------------------------------------------------------- run outcome
def outcome_status(result, summary=None) -> str:
    """The status a finished run gets from what it stored: 'not converged' when the
    result or summary says ``converged: false``; 'infeasible' when it says
    ``within_bounds: false`` or ``feasible: false``, or a motor check failed; else 'done'."""
    for part in (summary, result):
        if not isinstance(part, dict):
            continue
        if part.get("converged") is False:
            return "not converged"
        if part.get("within_bounds") is False or part.get("feasible") is False:
            return "infeasible"
        checks = part.get("motor_check")
        if isinstance(checks, list) and any(isinstance(m, dict) and m.get("ok") is False
                                            for m in checks):
            return "infeasible"
    return "done"


# --------------------------------------------------------------------------- export
def series_columns(result: dict, key: str, rows: int):
    """result[key] as a (rows, k) float array, or None when it is not a series of that length
    (a scalar, a string, a ragged list, another length, missing)."""
    v = result.get(key)
    if v is None or isinstance(v, (str, bytes, bool, dict)):
        return None
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return None
    if a.ndim == 0 or a.shape[0] != rows or a.size == 0:
        return None
    return a.reshape(rows, -1)


def _names_for(given, k: int, fallback) -> list[str]:
    given = list(given) if isinstance(given, (list, tuple)) else []
    if len(given) == k and all(isinstance(g, str) for g in given):
        return given
    fb = list(fallback)
    return fb if len(fb) == k else [f"{fallback[0] if fb else 'c'}_{j + 1}" for j in range(k)]


def _series_table(result: dict):
    """(names, rows) of the time series in a result dict, or None.

    Every record shape is accepted: analysis results (simulate, demo, web synthesis),
    plans (constant speed, time-optimal, free redundancy), web maxspeed runs...  A
    key whose value is not a series with one row per time sample (a scalar like the
    plan's ``path_length``, a per-motor list, a string) is left out, never an error.
    Column names are those of OUTPUT.csv (docs/output.md): ``theta2_deg`` ... keep the
    thesis's body numbering (ground = 1) for compatibility; motors are T12, T23, ...
    """
    if not isinstance(result, dict):
        return None
    t = series_columns(result, "t", np.size(result.get("t")) if isinstance(result.get("t"), list) else -1)
    if t is None or t.shape[1] != 1 or t.shape[0] < 1:
        return None
    N = t.shape[0]
    names, cols = ["t"], [t]
    seen = {"t"}

    def add(key, labels):
        a = series_columns(result, key, N)
        if a is None:
            return None
        labels = _names_for(labels, a.shape[1], [f"{key}_{j + 1}" for j in range(a.shape[1])])
        labels = [lb for lb in labels]
        if any(lb in seen for lb in labels):
            return None
        seen.update(labels)
        names.extend(labels)
        cols.append(a)
        return a

    n = 0
    for key in ("theta_deg", "torque", "omega"):
        a = series_columns(result, key, N)
        if a is not None:
            n = a.shape[1]
            break
    idx = [str(i + 2) for i in range(n)]
    tn = result.get("torque_names") or result.get("motors") or motor_names(n)
    pn = result.get("pin_force_names") or [nm.replace("T", "F", 1) for nm in motor_names(n)]
    add("theta_deg", [f"theta{i}_deg" for i in idx])
    add("omega", [f"omega{i}" for i in idx])
    add("alpha", [f"alpha{i}" for i in idx])
    add("torque", tn)
    add("ee", ["P_x", "P_y"])
    add("ee_speed", ["P_speed"])
    add("ee_rel", ["P_rel_x", "P_rel_y"])
    add("path_length", ["s"])
    add("s", ["s"])
    add("sdot", ["sdot"])
    add("u", ["u"])
    if add("pin_force_magnitude", pn) is None:
        F = series_columns(result, "pin_force", N)
        if F is not None and F.shape[1] % 2 == 0:
            k = F.shape[1] // 2
            mag = np.linalg.norm(F.reshape(N, k, 2), axis=2)
            labels = _names_for(pn, k, [f"F_{j + 1}" for j in range(k)])
            names.extend(labels)
            cols.append(mag)
    add("kinetic_energy", ["kinetic_energy"])
    add("potential_energy", ["potential_energy"])
    add("power", [f"power_{nm}" for nm in _names_for(tn, n, motor_names(n))] if n else [])
    return names, np.hstack(cols)


def point_array(value):
    """value as a (k, 2) float array of points, or None when it is not one (ragged, strings...)."""
    if value is None or isinstance(value, (str, bytes, dict)):
        return None
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return a if a.ndim == 2 and a.shape[1] == 2 and a.shape[0] >= 1 else None


def synthesis_part(result: dict):
    """The synthesis result dict inside a result (or the result itself), or None — also
    when its ``desired`` / ``generated`` are not lists of (x, y) points."""
    if not isinstance(result, dict):
        return None
    for s in (result, result.get("synthesis")):
        if (isinstance(s, dict) and point_array(s.get("desired")) is not None
                and point_array(s.get("generated")) is not None):
            return s
    return None


def synthesis_table(syn: dict):
    d = point_array(syn["desired"])
    g = point_array(syn["generated"])
    m = min(len(d), len(g))
    t = series_columns(syn, "times", len(syn["times"])) if isinstance(syn.get("times"), list) else None
    t = np.full(m, math.nan) if t is None or t.shape[1] != 1 else np.concatenate(
        [t[:m, 0], np.full(max(0, m - len(t)), math.nan)])
    err = np.linalg.norm(d[:m] - g[:m], axis=1)
    names = ["k", "t", "XPU", "XPG", "YPU", "YPG", "error"]
    rows = np.column_stack([np.arange(m), t, d[:m, 0], g[:m, 0], d[:m, 1], g[:m, 1], err])
    return names, rows


def _write_csv(path: Path, names, rows) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(names)
        for row in rows:
            w.writerow([_cell(v) for v in row])
    tmp.replace(path)


def _cell(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, (int, float, np.integer, np.floating)):
        v = float(v)
        return repr(v) if math.isfinite(v) else ""
    return "" if v is None else str(v)


def sizing_table(sizing):
    """(names, rows) of an actuator sizing dict (planning.actuator_sizing): one row per
    motor T12, T23, ...; None when it holds no per-motor lists."""
    if not isinstance(sizing, dict):
        return None
    cols = [k for k in ("peak_torque", "rms_torque", "peak_speed", "peak_power")
            if isinstance(sizing.get(k), list)]
    if not cols:
        return None
    k = len(sizing[cols[0]])
    cols = [c for c in cols if len(sizing[c]) == k]
    names = _names_for(sizing.get("motor"), k, motor_names(k))
    return ["motor"] + cols, [[nm] + [sizing[c][i] for c in cols] for i, nm in enumerate(names)]


def records_table(items):
    """(names, rows) of a list of flat dicts (pick & place catches, missed products):
    the scalar fields, in first-seen order; None when empty or not dicts."""
    if not isinstance(items, list) or not items or not all(isinstance(x, dict) for x in items):
        return None
    names = []
    for x in items:
        names += [k for k, v in x.items() if k not in names and (v is None or isinstance(v, (str, int, float)))]
    if not names:
        return None
    return names, [[x.get(k) for k in names] for x in items]


def write_export(rec: dict, out) -> list[Path]:
    """Write the export files of a run record (or a result dict) into the folder ``out``
    (which must exist): run.json, series.csv (time series), synthesis.csv (desired /
    generated points), sizing.csv (per motor), catches.csv / missed.csv (pick & place),
    table.csv (a study's evaluated designs) — each only when the record holds it.  Returns the files written."""
    out = Path(out)
    files = []
    p = out / "run.json"
    tmp = p.with_suffix(".json.tmp")
    tmp.write_text(dumps(rec) + "\n", encoding="utf-8")
    tmp.replace(p)
    files.append(p)
    result = rec.get("result") if "result" in rec and "status" in rec else rec
    result = result if isinstance(result, dict) else {}
    tables = [("series.csv", _series_table(result))]
    syn = synthesis_part(result)
    tables.append(("synthesis.csv", synthesis_table(syn) if syn else None))
    sizing = result.get("sizing") if isinstance(result.get("sizing"), dict) else result.get("actuator_sizing")
    tables.append(("sizing.csv", sizing_table(sizing)))
    tables.append(("catches.csv", records_table(result.get("catches"))))
    tables.append(("missed.csv", records_table(result.get("missed_list"))))
    tables.append(("table.csv", records_table(result.get("table"))))   # a study's designs
    for name, table in tables:
        if table:
            _write_csv(out / name, *table)
            files.append(out / name)
    return files


@contextmanager
def staging_dir(out_dir):
    """``with staging_dir(out) as tmp: write into tmp`` — the files appear in ``out`` only
    when the block succeeds (a temporary folder — a sibling when ``out`` is new, a hidden
    one inside it when it exists — then renames); on an error the
    temporary folder is removed and ``out`` is left as it was.  Files already in ``out``
    that the block does not write are kept."""
    import shutil
    import tempfile
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("out", str(out), "exists and is not a folder", "command line")
    inside = out.is_dir()
    if inside:   # stage inside it (its parent may not be writable: --out .)
        tmp = Path(tempfile.mkdtemp(prefix=".robopt-staging-", dir=out))
    else:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        yield tmp
        if not inside:
            tmp.rename(out)
            return
        files = sorted((f for f in tmp.rglob("*") if f.is_file()),
                       key=lambda f: (f.name == "report.html", str(f)))  # the page last
        for f in files:
            dest = out / f.relative_to(tmp)
            dest.parent.mkdir(parents=True, exist_ok=True)
            f.replace(dest)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def export_record(rec: dict, out_dir) -> list[Path]:
    """run.json plus the CSV tables of a run (see :func:`write_export`) in ``out_dir``,
    written all or nothing (:func:`staging_dir`).  Returns the files in ``out_dir``."""
    out = Path(out_dir)
    with staging_dir(out) as tmp:
        files = write_export(rec, tmp)
    return [out / f.relative_to(tmp) for f in files]


# --------------------------------------------------------------------------- small helpers
def _statements(script: str):
    return [s.strip() for s in script.split(";") if s.strip()]


def _run_id(value) -> int:
    try:
        rid = int(str(value).strip().lstrip("#"))
    except (TypeError, ValueError):
        raise InputError("run", value, "must be a run id (a positive integer)", "store") from None
    if not 1 <= rid <= MAX_ID:  # SQLite integers are 64-bit: a larger id is no run
        raise InputError("run", value, f"must be a run id (an integer from 1 to {MAX_ID})", "store")
    return rid


def _ref(row, prefix):
    name = row[f"{prefix}_name"]
    return None if name is None else {"name": name, "version": row[f"{prefix}_version"]}


def _label(ref):
    return None if ref is None else f"{ref['name']} v{ref['version']}"


def _flatten(obj, prefix, out=None, depth=0):
    out = {} if out is None else out
    if isinstance(obj, dict) and depth < 4:
        for k, v in obj.items():
            _flatten(v, f"{prefix}.{k}", out, depth + 1)
    elif isinstance(obj, list) and obj and isinstance(obj[0], dict) and depth < 4:
        for i, v in enumerate(obj):
            _flatten(v, f"{prefix}[{i}]", out, depth + 1)
    else:
        out[prefix] = obj
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
