"""A bounded job queue for long runs started from the web page — each job in its own process.

At most ``workers`` jobs run at once and at most ``max_queued`` wait;
:meth:`JobQueue.submit` raises :class:`QueueFull` beyond that (the API answers
429).  A job submitted with ``process=True`` (what the web app does) runs in a
worker process of its own (multiprocessing ``forkserver``, the package
preloaded, at ``nice`` +19), so a job that holds the GIL, hangs or crashes never
blocks the server:

- progress travels over a pipe (points batched every 50 ms) to a reader thread
  in the server, which updates the :class:`Job` and wakes its listeners (the
  server-sent-events stream and the polling endpoint read the same Job);
- cancel sets a shared event that the job's progress callback checks (it raises
  :class:`JobCancelled`); a job that has not stopped ``CANCEL_GRACE`` seconds
  later is terminated (SIGTERM, then SIGKILL), so cancel ends a job within 1 s;
- a worker that dies without a result (a crash, kill -9, out of memory) marks
  its job ``failed`` with the exit code; other jobs and the server go on;
- :meth:`JobQueue.shutdown` terminates every worker (the server's SIGTERM).

``process=False`` (the default, kept for the Python API) runs ``fn(job)`` on a
thread as before: cancellation is then cooperative only.
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass, field

from ..errors import InputError, RobotError
from ..store import plain

STATUSES = ("queued", "running", "done", "failed", "cancelled")
HISTORY = 400         # progress points kept per job (older ones are thinned)
RECENT = 2000         # numbered points kept for event streams
CANCEL_GRACE = 0.5    # s: a cancelled worker still running after this is terminated
KILL_GRACE = 0.25     # s: ... and killed this long after SIGTERM
FLUSH = 0.05          # s: a worker sends its progress points at most this often
PRELOAD = ["robopt.web.runs"]  # imported once by the forkserver; each job forks from it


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
    pid: int | None = None
    seq: int = 0                       # progress points received so far
    cancel_event: object = field(default_factory=threading.Event)
    lock: threading.Lock = field(default_factory=threading.Lock)
    recent: deque = field(default_factory=lambda: deque(maxlen=RECENT))
    listeners: set = field(default_factory=set)

    # -- progress (thread mode: called by the job; process mode: by the reader) ---
    def report(self, iteration, error, elapsed, label=""):
        """The synthesis progress callback: record, and stop if cancelled."""
        if self.cancel_event.is_set():
            raise JobCancelled()
        self._add([_point(iteration, error, elapsed, label)])

    def _add(self, points):
        with self.lock:
            for p in points:
                self.seq += 1
                self.progress = p
                self.history.append(p)
                self.recent.append((self.seq, p))
            if len(self.history) > HISTORY:
                self.history = self.history[::2]
        self.notify()

    def check(self):
        """Raise JobCancelled if cancelled (for jobs without a progress callback)."""
        if self.cancel_event.is_set():
            raise JobCancelled()

    @property
    def cancelled(self) -> bool:
        return self.cancel_event.is_set()

    @property
    def ended(self) -> bool:
        return self.status not in ("queued", "running")

    # -- listeners (the event streams) -------------------------------------------
    def listen(self, callback):
        """``callback()`` is called (from any thread) after every change."""
        with self.lock:
            self.listeners.add(callback)

    def unlisten(self, callback):
        with self.lock:
            self.listeners.discard(callback)

    def notify(self):
        with self.lock:
            callbacks = list(self.listeners)
        for cb in callbacks:
            try:
                cb()
            except Exception:  # a closed event loop: the stream is gone
                pass

    def points_since(self, seq: int) -> tuple[int, list]:
        """(last seq, the points numbered after ``seq`` still kept)."""
        with self.lock:
            return self.seq, [p for k, p in self.recent if k > seq]

    def to_dict(self, history: bool = True) -> dict:
        with self.lock:
            now = time.time()
            d = {"id": self.id, "kind": self.kind, "label": self.label, "status": self.status,
                 "created": self.created, "started": self.started, "finished": self.finished,
                 "elapsed": None if self.started is None else (self.finished or now) - self.started,
                 "progress": self.progress, "run_id": self.run_id, "summary": self.summary,
                 "error": self.error, "points": self.seq, "pid": self.pid}
            if history:
                d["history"] = list(self.history)
            return d


def _point(iteration, error, elapsed, label=""):
    e = float(error)
    return {"iteration": int(iteration), "error": e if e == e and abs(e) != float("inf") else None,
            "elapsed": float(elapsed), "label": str(label or "")}


# ----------------------------------------------------------------------------- the worker side
class WorkerJob:
    """What a job function gets inside its worker process: ``report``/``check``
    like :class:`Job`, with progress batched over the pipe."""

    def __init__(self, conn, cancel_event):
        self.conn, self.cancel_event = conn, cancel_event
        self.buffer, self.last = [], 0.0

    @property
    def cancelled(self) -> bool:
        return self.cancel_event.is_set()

    def check(self):
        if self.cancel_event.is_set():
            raise JobCancelled()

    def report(self, iteration, error, elapsed, label=""):
        self.check()
        self.buffer.append(_point(iteration, error, elapsed, label))
        now = time.monotonic()
        if now - self.last >= FLUSH:
            self.flush()
            self.last = now

    def flush(self):
        if self.buffer:
            self.conn.send(("progress", self.buffer))
            self.buffer = []


def _lower_priority():
    """Let the server's requests come first: the job runs at ``nice`` +19 (the weakest
    ordinary priority; Linux's SCHED_IDLE class would shave the API's latency further but can
    starve a job outright on a busy machine — docs/decisions.md)."""
    try:
        os.nice(19)
    except OSError:
        pass


def _worker_main(conn, cancel_event, fn, args):
    """Entry point of a job's process: run ``fn(job, *args)`` and send one final message."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the server, which ends us
    _die_with_parent()
    _lower_priority()
    job = WorkerJob(conn, cancel_event)
    try:
        run_id, summary = fn(job, *args)
        job.flush()
        msg = ("cancelled",) if job.cancelled else ("done", run_id, plain(summary))
    except JobCancelled:
        msg = ("cancelled",)
    except BaseException as exc:  # noqa: BLE001 - reported to the server as the job's error
        msg = ("failed", getattr(exc, "run_id", None), failure(exc))
    try:
        conn.send(msg)
    finally:
        conn.close()


def _die_with_parent():
    """Linux: the kernel kills this worker when its parent (the fork server, which itself ends
    with the web server) goes — so a server killed with -9 leaves no job computing on."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def failure(exc) -> dict:
    """The job's ``error`` record for an exception."""
    if isinstance(exc, InputError):
        return error_dict(exc)
    if isinstance(exc, RobotError):
        return {"field": None, "value": None, "allowed": None, "message": str(exc),
                "type": type(exc).__name__}
    return {"field": None, "value": None, "allowed": None,
            "message": f"internal error: {type(exc).__name__}: {exc}"[:2000],
            "type": type(exc).__name__, "trace": traceback.format_exc(limit=5)}


def _context():
    try:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(PRELOAD)
        return ctx
    except ValueError:  # no forkserver on this platform
        return mp.get_context("spawn")


# ----------------------------------------------------------------------------- the queue
class JobQueue:
    """``submit(kind, fn, label)``: run ``fn(job) -> (run_id, summary)`` on a worker thread, or
    ``submit(kind, fn, label, process=True, args=(...))``: ``fn(job, *args)`` in a process
    (``fn`` and ``args`` picklable: a module-level function and plain data)."""

    def __init__(self, workers: int = 2, max_queued: int = 4, keep: int = 200):
        if workers < 1 or max_queued < 0:
            raise ValueError("workers >= 1 and max_queued >= 0")
        self.workers, self.max_queued, self.keep = workers, max_queued, keep
        self._jobs: dict[int, Job] = {}
        self._work: dict[int, tuple] = {}    # job id -> (fn, args, process) until it starts
        self._pending: deque = deque()       # queued job ids, in order
        self._procs: dict[int, object] = {}  # running job id -> Process (process mode)
        self._running = 0
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self._ctx = None
        self._closed = False

    @property
    def capacity(self) -> int:
        return self.workers + self.max_queued

    def active(self) -> int:
        with self._lock:
            return sum(not j.ended for j in self._jobs.values())

    def warm_up(self):
        """Start the forkserver (preloading the package) so the first job starts quickly."""
        ctx = self._get_ctx()
        if ctx.get_start_method() == "forkserver":
            from multiprocessing import forkserver
            forkserver.ensure_running()

    def reopen(self):
        """Accept jobs again after :meth:`shutdown` (an app started anew)."""
        with self._lock:
            self._closed = False

    def _get_ctx(self):
        if self._ctx is None:
            self._ctx = _context()
        return self._ctx

    def submit(self, kind: str, fn, label: str = "", *, process: bool = False, args: tuple = ()) -> Job:
        with self._lock:
            if self._closed:
                raise QueueFull("the server is shutting down")
            active = sum(not j.ended for j in self._jobs.values())
            if active >= self.capacity:
                raise QueueFull(f"{active} jobs queued or running (at most {self.capacity}); "
                                "try again when one has finished")
            if process:
                ctx = self._get_ctx()
                job = Job(next(self._ids), kind, label, cancel_event=ctx.Event())
            else:
                job = Job(next(self._ids), kind, label)
            self._jobs[job.id] = job
            self._work[job.id] = (fn, tuple(args), process)
            self._pending.append(job.id)
            self._forget_old()
        self._dispatch()
        return job

    def _forget_old(self):
        done = [j for j in self._jobs.values() if j.ended]
        for j in sorted(done, key=lambda j: j.id)[:max(0, len(done) - self.keep)]:
            del self._jobs[j.id]

    def _dispatch(self):
        """Start queued jobs while fewer than ``workers`` run."""
        while True:
            with self._lock:
                if self._closed or self._running >= self.workers or not self._pending:
                    return
                job = self._jobs.get(self._pending.popleft())
                if job is None or job.ended:
                    continue
                fn, args, process = self._work.pop(job.id)
                self._running += 1
                with job.lock:
                    job.status, job.started = "running", time.time()
            try:
                if process:
                    self._start_process(job, fn, args)
                else:
                    threading.Thread(target=self._run_thread, args=(job, fn), daemon=True,
                                     name=f"robopt-job-{job.id}").start()
            except Exception as exc:  # could not start a worker: the job fails, the queue goes on
                self._finish(job, "failed", None, None, failure(exc))
            job.notify()

    def _start_process(self, job: Job, fn, args):
        ctx = self._get_ctx()
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_worker_main, args=(child, job.cancel_event, fn, args),
                           name=f"robopt-job-{job.id}", daemon=True)
        proc.start()
        child.close()
        with self._lock:
            self._procs[job.id] = proc
        job.pid = proc.pid
        threading.Thread(target=self._read, args=(job, parent, proc), daemon=True,
                         name=f"robopt-job-{job.id}-reader").start()

    def _read(self, job: Job, conn, proc):
        final = None
        try:
            while True:
                try:
                    msg = conn.recv()
                except (EOFError, OSError):
                    break
                except Exception as exc:  # a message that does not unpickle: the job failed
                    final = ("failed", None, failure(exc))
                    break
                if msg[0] == "progress":
                    job._add(msg[1])
                else:
                    final = msg
        finally:
            conn.close()
        proc.join(2.0)
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)
        with self._lock:
            self._procs.pop(job.id, None)
        if job.cancelled and (final is None or final[0] != "done"):
            self._finish(job, "cancelled", None, None, None)
        elif final is None:
            code = proc.exitcode
            how = (f"was killed by signal {-code}" if code is not None and code < 0
                   else f"exited with code {code}")
            self._finish(job, "failed", None, None,
                         {"field": None, "value": None, "allowed": None, "type": "WorkerDied",
                          "message": f"the job's worker process {how} without a result "
                                     "(a crash or out of memory); nothing else was affected"})
        elif final[0] == "done":
            self._finish(job, "done", final[1], final[2], None)
        elif final[0] == "failed":
            self._finish(job, "failed", final[1], None, final[2])
        else:
            self._finish(job, "cancelled", None, None, None)

    def _run_thread(self, job: Job, fn):
        try:
            run_id, summary = fn(job)
            status, error = ("cancelled", None) if job.cancelled else ("done", None)
        except JobCancelled:
            run_id, summary, status, error = None, None, "cancelled", None
        except Exception as exc:  # keep the server alive, say what happened
            run_id, summary, status, error = getattr(exc, "run_id", None), None, "failed", failure(exc)
        self._finish(job, status, run_id, summary, error)

    def _finish(self, job: Job, status, run_id, summary, error):
        with job.lock:
            was_running = job.status == "running"
            job.status, job.finished = status, time.time()
            job.run_id, job.summary, job.error = run_id, summary, error
        with self._lock:
            if was_running:
                self._running -= 1
        job.notify()
        self._dispatch()

    def get(self, job_id: int) -> Job | None:
        with self._lock:
            return self._jobs.get(job_id)

    def list(self) -> list[Job]:
        with self._lock:
            return sorted(self._jobs.values(), key=lambda j: -j.id)

    def cancel(self, job_id: int) -> Job | None:
        """Cancel a job: a queued one never starts; a running one stops at its next progress
        report, and a worker process still running ``CANCEL_GRACE`` s later is terminated."""
        job = self.get(job_id)
        if job is None:
            return None
        with job.lock:
            status = job.status
            if status in ("queued", "running"):
                job.cancel_event.set()
            if status == "queued":
                job.status, job.finished = "cancelled", time.time()
        if status == "queued":
            with self._lock:
                self._work.pop(job.id, None)
            job.notify()
        elif status == "running":
            with self._lock:
                proc = self._procs.get(job.id)
            if proc is not None:
                threading.Thread(target=self._stop, args=(proc, CANCEL_GRACE), daemon=True).start()
        return job

    @staticmethod
    def _stop(proc, grace: float):
        proc.join(grace)
        if proc.is_alive():
            proc.terminate()
            proc.join(KILL_GRACE)
            if proc.is_alive():
                proc.kill()

    def shutdown(self, wait: bool = False):
        """Cancel everything; terminate the worker processes (at most ~0.3 s)."""
        with self._lock:
            self._closed = True
            procs = list(self._procs.values())
            jobs = list(self._jobs.values())
        for j in jobs:
            j.cancel_event.set()
            if j.status == "queued":
                with j.lock:
                    j.status, j.finished = "cancelled", time.time()
        for p in procs:
            if p.is_alive():
                p.terminate()
        deadline = time.monotonic() + KILL_GRACE
        for p in procs:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(0.1)
        if wait:
            for j in jobs:
                while not j.ended:
                    time.sleep(0.01)


def plain_value(v):
    """A JSON-safe rendering of an offending value."""
    import json
    v = plain(v)
    try:
        text = json.dumps(v, allow_nan=False)
        return v if len(text) <= 2000 else text[:2000] + "..."
    except (TypeError, ValueError):
        return repr(v)[:2000]


def error_dict(exc: InputError) -> dict:
    return {"field": exc.field, "value": plain_value(exc.value), "allowed": exc.allowed,
            "source": exc.source, "message": str(exc)}
