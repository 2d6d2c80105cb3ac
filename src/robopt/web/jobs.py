"""A bounded job queue for long runs started from the web page.

At most ``workers`` jobs run at once (threads; the numerics release the GIL
often enough that the server answers while they run — docs/web.md gives the
measured response times) and at most ``max_queued`` wait; :meth:`JobQueue.submit`
raises :class:`QueueFull` beyond that (the API answers 429).  Each job keeps
its live progress (iteration, error, elapsed, label) and a short history for
the page to poll.  Cancelling sets a flag; a job's progress callback raises
:class:`JobCancelled` at its next report, and a job not yet started never runs.
"""

from __future__ import annotations

import itertools
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from ..errors import InputError, RobotError

STATUSES = ("queued", "running", "done", "failed", "cancelled")
HISTORY = 400  # progress points kept per job (older ones are thinned)


class QueueFull(RuntimeError):
    """Too many jobs queued or running."""


class JobCancelled(Exception):
    """Raised inside a job (from its progress callback) once it is cancelled."""


@dataclass
class Job:
    id: int
    kind: str
    label: str = ""
    status: str = "queued"
    created: float = field(default_factory=time.time)
    started: float | None = None
    finished: float | None = None
    progress: dict | None = None
    history: list = field(default_factory=list)
    run_id: int | None = None
    summary: dict | None = None
    error: dict | None = None
    cancel_event: threading.Event = field(default_factory=threading.Event)
    lock: threading.Lock = field(default_factory=threading.Lock)

    # -- called from the worker -------------------------------------------------
    def report(self, iteration, error, elapsed, label=""):
        """The synthesis progress callback: record, and stop if cancelled."""
        if self.cancel_event.is_set():
            raise JobCancelled()
        point = {"iteration": int(iteration), "error": float(error), "elapsed": float(elapsed),
                 "label": str(label or "")}
        with self.lock:
            self.progress = point
            self.history.append(point)
            if len(self.history) > HISTORY:
                self.history = self.history[::2]

    def check(self):
        """Raise JobCancelled if cancelled (for jobs without a progress callback)."""
        if self.cancel_event.is_set():
            raise JobCancelled()

    @property
    def cancelled(self) -> bool:
        return self.cancel_event.is_set()

    def to_dict(self, history: bool = True) -> dict:
        with self.lock:
            now = time.time()
            d = {"id": self.id, "kind": self.kind, "label": self.label, "status": self.status,
                 "created": self.created, "started": self.started, "finished": self.finished,
                 "elapsed": None if self.started is None else (self.finished or now) - self.started,
                 "progress": self.progress, "run_id": self.run_id, "summary": self.summary,
                 "error": self.error}
            if history:
                d["history"] = list(self.history)
            return d


class JobQueue:
    """``submit(kind, fn, label)``: run ``fn(job) -> (run_id, summary)`` on a worker."""

    def __init__(self, workers: int = 2, max_queued: int = 4, keep: int = 200):
        if workers < 1 or max_queued < 0:
            raise ValueError("workers >= 1 and max_queued >= 0")
        self.workers, self.max_queued, self.keep = workers, max_queued, keep
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="robopt-job")
        self._jobs: dict[int, Job] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    @property
    def capacity(self) -> int:
        return self.workers + self.max_queued

    def active(self) -> int:
        with self._lock:
            return sum(j.status in ("queued", "running") for j in self._jobs.values())

    def submit(self, kind: str, fn, label: str = "") -> Job:
        with self._lock:
            active = sum(j.status in ("queued", "running") for j in self._jobs.values())
            if active >= self.capacity:
                raise QueueFull(f"{active} jobs queued or running (at most {self.capacity}); "
                                "try again when one has finished")
            job = Job(next(self._ids), kind, label)
            self._jobs[job.id] = job
            self._forget_old()
        self._pool.submit(self._run, job, fn)
        return job

    def _forget_old(self):
        done = [j for j in self._jobs.values() if j.status not in ("queued", "running")]
        for j in sorted(done, key=lambda j: j.id)[:max(0, len(done) - self.keep)]:
            del self._jobs[j.id]

    def _run(self, job: Job, fn):
        with job.lock:
            if job.cancel_event.is_set():
                job.status, job.finished = "cancelled", time.time()
                return
            job.status, job.started = "running", time.time()
        try:
            run_id, summary = fn(job)
            status, error = ("cancelled", None) if job.cancelled else ("done", None)
        except JobCancelled:
            run_id, summary, status, error = None, None, "cancelled", None
        except InputError as exc:
            run_id, summary, status = getattr(exc, "run_id", None), None, "failed"
            error = error_dict(exc)
        except RobotError as exc:
            run_id, summary, status = getattr(exc, "run_id", None), None, "failed"
            error = {"field": None, "value": None, "allowed": None, "message": str(exc),
                     "type": type(exc).__name__}
        except Exception as exc:  # a bug: keep the server alive, say what happened
            run_id, summary, status = None, None, "failed"
            error = {"field": None, "value": None, "allowed": None,
                     "message": f"internal error: {type(exc).__name__}: {exc}",
                     "type": type(exc).__name__, "trace": traceback.format_exc(limit=5)}
        with job.lock:
            job.status, job.finished = status, time.time()
            job.run_id, job.summary, job.error = run_id, summary, error

    def get(self, job_id: int) -> Job | None:
        with self._lock:
            return self._jobs.get(job_id)

    def list(self) -> list[Job]:
        with self._lock:
            return sorted(self._jobs.values(), key=lambda j: -j.id)

    def cancel(self, job_id: int) -> Job | None:
        job = self.get(job_id)
        if job is None:
            return None
        with job.lock:
            if job.status in ("queued", "running"):
                job.cancel_event.set()
                if job.status == "queued":
                    job.status, job.finished = "cancelled", time.time()
        return job

    def shutdown(self, wait: bool = False):
        for j in self.list():
            j.cancel_event.set()
        self._pool.shutdown(wait=wait, cancel_futures=True)


def plain_value(v):
    """A JSON-safe rendering of an offending value."""
    from ..store import plain
    v = plain(v)
    try:
        import json
        json.dumps(v, allow_nan=False)
        text = json.dumps(v)
        return v if len(text) <= 2000 else text[:2000] + "..."
    except (TypeError, ValueError):
        return repr(v)[:2000]


def error_dict(exc: InputError) -> dict:
    return {"field": exc.field, "value": plain_value(exc.value), "allowed": exc.allowed,
            "source": exc.source, "message": str(exc)}
