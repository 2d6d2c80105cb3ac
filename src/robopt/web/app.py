"""The ROBOPT web app: a JSON API (OpenAPI at /docs, /openapi.json) and the CAD page.

``create_app(store_path)`` builds the FastAPI app; ``robopt serve`` runs it on
loopback.  Everything the page needs is served from ``static/`` — nothing is
fetched from elsewhere at run time.  See docs/web.md for the routes.
"""

from __future__ import annotations

import asyncio
import json
import re
import threading
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Annotated

import numpy as np
from fastapi import FastAPI, Path as PathParam, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import ValidationError
from sse_starlette.sse import EventSourceResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from .. import __version__
from ..errors import InputError, RobotError
from ..paths import (points_from_csv_text, points_from_json_text, path_from_svg, Polyline, SplinePath,
                     svg_document_paths)
from ..store import Store, plain
from . import runs
from .jobs import JobQueue, QueueFull, error_dict, plain_value
from ..records import run_kind_aliases
from .models import (ID_MAX, PARAMS, CompareBody, ConvertBody, DesignBody, ImportBody, JobBody, NameBody,
                     PathBody, ScenarioBody)

StoreId = Annotated[int, PathParam(ge=1, le=ID_MAX, description="a store id, 1 to 2^63 - 1")]

STATIC = Path(__file__).resolve().parent / "static"
MAX_BODY = 1_000_000  # bytes


def _json(data, status=200, headers=None) -> Response:
    body = json.dumps(plain(data), allow_nan=False, separators=(",", ":"))
    return Response(body, status_code=status, media_type="application/json", headers=headers)


def _problem(status, message, field=None, value=None, allowed=None, headers=None, **extra) -> Response:
    return _json({"field": field, "value": plain_value(value), "allowed": allowed, "message": message,
                  **extra}, status, headers=headers)


class BodyLimit:
    """ASGI middleware: refuse request bodies over ``limit`` bytes with 413.

    A declared Content-Length over the limit is refused at once; a body without one
    (chunked) is read here, counting, before the app sees it — so a streamed body
    over the limit gets 413 too (not the app's parse error)."""

    def __init__(self, app, limit: int = MAX_BODY):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = None
        for k, v in scope.get("headers", []):
            if k == b"content-length":
                try:
                    declared = int(v)
                except ValueError:
                    declared = -1
                if declared < 0 or declared > self.limit:
                    return await _reject(send, 413, "body", declared, f"at most {self.limit} bytes",
                                         f"request body too large (limit {self.limit} bytes)")
        if scope.get("method") in ("GET", "HEAD", "OPTIONS"):
            return await self.app(scope, receive, send)
        chunks, seen = [], 0
        while True:
            msg = await receive()
            if msg["type"] != "http.request":
                return  # the client went away
            body = msg.get("body", b"")
            seen += len(body)
            if seen > self.limit:
                return await _reject(send, 413, "body", seen, f"at most {self.limit} bytes",
                                     f"request body too large (limit {self.limit} bytes)")
            chunks.append(body)
            if not msg.get("more_body", False):
                break
        whole, replayed = b"".join(chunks), False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": whole, "more_body": False}
            return await receive()
        await self.app(scope, replay, send)


LOOPBACK = ("127.0.0.1", "localhost", "::1")


def host_name(value: str) -> str:
    """The host name of a Host header or of an Origin's authority: no port, no brackets, lower case."""
    value = value.strip().lower()
    if value.startswith("["):
        return value[1:value.find("]")] if "]" in value else value
    if value.count(":") == 1:
        value = value.split(":", 1)[0]
    return value.rstrip(".")


class HostCheck:
    """ASGI middleware, the DNS-rebinding defence: serve only requests whose Host
    header names an allowed host (loopback names, the ``--host`` given, every
    ``--allow-host``) — others get 400 — and refuse a cross-site ``Origin`` (403)."""

    def __init__(self, app, allowed):
        self.app = app
        self.allowed = {host_name(h) for h in allowed if h}

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        host = origin = None
        for k, v in scope.get("headers", []):
            if k == b"host":
                host = v.decode("latin-1")
            elif k == b"origin":
                origin = v.decode("latin-1")
        allowed = ", ".join(sorted(self.allowed)) + " (robopt serve --allow-host NAME adds one)"
        # Starlette's in-process TestClient (peer "testclient", never a socket address) may use its
        # default host name "testserver"; no request from the network can look like that
        in_process = (scope.get("client") or ("",))[0] == "testclient" and host == "testserver"
        if not in_process and (host is None or host_name(host) not in self.allowed):
            return await _reject(send, 400, "Host", host, allowed,
                                 f"host {host!r} is not served here (DNS rebinding defence)")
        if origin is not None:
            scheme, _, rest = origin.partition("://")
            if scheme not in ("http", "https") or host_name(rest.split("/", 1)[0]) not in self.allowed:
                return await _reject(send, 403, "Origin", origin, allowed,
                                     f"requests from origin {origin!r} are refused (cross-site)")
        await self.app(scope, receive, send)


async def _reject(send, status, field, value, allowed, message):
    body = json.dumps({"field": field, "value": plain_value(value), "allowed": allowed,
                       "message": message}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode())]})
    await send({"type": "http.response.body", "body": body})


TYPE_TAG = re.compile(r"^(float|int|str|bool|list|dict|tuple|none|literal|function-\w+|json-or-python|"
                      r"constrained-\w+|tagged-union|nullable|union)(\[.*\])?$", re.I)


def _loc(err) -> str:
    """An error's field path without pydantic's union-member tags ("list[float]", "literal[...]")."""
    return ".".join(str(p) for p in err.get("loc", ()) if p != "body" and not TYPE_TAG.match(str(p)))


def _best(errs):
    """The error to name first: for a union, the member that got furthest (the longest path)."""
    return max(errs, key=lambda e: (len(e.get("loc", ())), -errs.index(e))) if errs else {}


def _validation_response(exc) -> Response:
    errs = exc.errors()
    first = _best(errs)
    field = _loc(first) or "body"
    msg = first.get("msg", "invalid request")
    ctx = first.get("ctx") or {}
    allowed = msg
    if "expected" in ctx:
        allowed = f"one of {ctx['expected']}"
    return _problem(422, f"field '{field}': {msg}", field=field, value=first.get("input"), allowed=allowed,
                    errors=[{"field": _loc(e) or "body", "message": e.get("msg")} for e in errs[:20]])


async def _events(job):
    loop = asyncio.get_running_loop()
    changed = asyncio.Event()

    def wake():
        loop.call_soon_threadsafe(changed.set)
    job.listen(wake)
    try:
        seq, _ = job.points_since(0)
        yield {"event": "job", "data": _dumps(job.to_dict())}
        while True:
            if job.ended:
                last, points = job.points_since(seq)
                if points:
                    yield {"event": "progress", "data": _dumps({"points": points, "status": job.status})}
                yield {"event": "end", "data": _dumps(job.to_dict(history=False))}
                return
            try:
                await asyncio.wait_for(changed.wait(), 5.0)
            except asyncio.TimeoutError:
                continue
            changed.clear()
            last, points = job.points_since(seq)
            if points or last != seq:
                seq = last
                d = job.to_dict(history=False)
                yield {"event": "progress", "data": _dumps({"points": points, "status": d["status"],
                                                           "elapsed": d["elapsed"], "seq": seq})}
            await asyncio.sleep(0.05)  # at most 20 events a second; points in between are batched
    finally:
        job.unlisten(wake)


class _Problem(Exception):
    """A 4xx answer with the error shape {field, value, allowed, message} (404, 409, ...)."""

    def __init__(self, status, message, field=None, value=None, allowed=None, **extra):
        super().__init__(message)
        self.status, self.message, self.field, self.value, self.allowed, self.extra = \
            status, message, field, value, allowed, extra


def _dumps(data) -> str:
    return json.dumps(plain(data), allow_nan=False, separators=(",", ":"))


def _safe_name(name: str | None, default: str) -> str:
    name = (name or "").strip()
    name = re.sub(r"[^\w .,()+\-]", "_", name)[:120].strip()
    return name or default


def create_app(store_path: str | Path = "robopt.db", *, workers: int = 2, max_queued: int = 4,
               allow_hosts=(), isolate: bool = True) -> FastAPI:
    """The app.  ``allow_hosts``: host names served besides the loopback names (the
    ``--host`` given and every ``--allow-host``).  ``isolate``: run each job in a
    worker process of its own (the default; ``False`` runs jobs on threads)."""
    store = Store(store_path)
    store_file = str(store.path)
    jobs = JobQueue(workers=workers, max_queued=max_queued)

    @asynccontextmanager
    async def lifespan(app):
        jobs.reopen()
        if isolate:
            threading.Thread(target=jobs.warm_up, daemon=True, name="robopt-forkserver").start()
        yield
        jobs.shutdown()

    app = FastAPI(lifespan=lifespan, title="ROBOPT", version=__version__,
                  description="Computer-aided design of high-speed planar robot arms: designs, desired "
                              "paths, synthesis, exact planning, pick & place, and their runs in the "
                              "project store. Units are the design's (ft-slug-s or m-kg-s).")
    app.state.store, app.state.jobs = store, jobs
    cache = {}
    # Quick handlers (no store, no file) are `async def`: they run on the event loop, without a hop
    # to the thread pool — under 50 parallel clients that hop (GIL hand-overs among 40 threads)
    # was most of the latency.  Store reads and job submission stay `def` (thread pool).
    app.add_middleware(BodyLimit, limit=MAX_BODY)
    app.add_middleware(HostCheck, allowed=(*LOOPBACK, *allow_hosts))  # outermost: first to run

    @app.exception_handler(InputError)
    async def _input_error(request, exc: InputError):
        return _json(error_dict(exc), 422)

    @app.exception_handler(RequestValidationError)
    async def _req_validation(request, exc):
        return _validation_response(exc)

    @app.exception_handler(ValidationError)
    async def _validation(request, exc):
        return _validation_response(exc)

    @app.exception_handler(RobotError)
    async def _robot_error(request, exc):
        return _problem(400, str(exc), type=type(exc).__name__)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request, exc):
        return _problem(exc.status_code, str(exc.detail), headers=getattr(exc, "headers", None))

    @app.exception_handler(RecursionError)
    async def _recursion(request, exc):
        return _problem(400, "the request is nested too deeply", field="body")

    @app.exception_handler(Exception)
    async def _internal(request, exc):
        return _problem(500, f"internal error: {type(exc).__name__}")

    # ------------------------------------------------------------------ page
    @app.get("/", include_in_schema=False)
    def index():
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-cache"})

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    # ------------------------------------------------------------------ meta
    @app.get("/api/health", tags=["meta"])
    async def health():
        return {"ok": True, "version": __version__, "store": str(store.path),
                "jobs_active": jobs.active(), "jobs_capacity": jobs.capacity, "workers": jobs.workers}

    @app.get("/api/examples", tags=["meta"])
    def examples():
        if "examples" not in cache:
            cache["examples"] = _dumps(runs.examples())
        return Response(cache["examples"], media_type="application/json")

    # ------------------------------------------------------------------ designs
    @app.post("/api/designs/validate", tags=["designs"])
    async def validate_design(body: DesignBody):
        """Validate a design (the design file's tables as JSON) exactly as the CLI does."""
        arm = runs.build_arm(body.design)
        from ..model import arm_to_dict
        return _json({"ok": True, "design": arm_to_dict(arm), "n": arm.n, "reach": arm.reach,
                      "units": arm.unit_names, "torque_bounds": arm.torque_bounds()})

    @app.post("/api/designs", status_code=201, tags=["designs"])
    def save_design(body: DesignBody):
        arm = runs.build_arm(body.design)
        from ..model import arm_to_dict
        name = _safe_name(body.name or arm.name, "web design")
        did = store.save_design(name, arm_to_dict(arm))
        rec = store.get_design(did)
        return _json({k: rec[k] for k in ("id", "name", "version", "created")}, 201)

    @app.get("/api/designs", tags=["designs"])
    def list_designs():
        """Every saved design name with its latest version and that version's ``id`` (to open it)."""
        return _json(_with_ids("design"))

    @app.get("/api/designs/{design_id}", tags=["designs"])
    def get_design(design_id: StoreId):
        return _json(store.get_design(design_id))

    # ------------------------------------------------------------------ paths
    @app.post("/api/paths/preview", tags=["paths"])
    def preview_path(body: PathBody):
        """Sample a path (parametric, expression, SVG data, points or a sketch) for the live preview."""
        path = runs.build_path(body.path)
        return _json(runs.preview(path, body.samples))

    @app.post("/api/paths/import", tags=["paths"])
    def import_path(body: ImportBody):
        """CSV points, JSON points/polylines or SVG path data -> a path (its dict and a preview)."""
        src = "import"
        if body.format == "svg":
            # path data, or a whole SVG document (its <path> elements, transforms applied)
            text = body.text.lstrip()
            d = svg_document_paths(text, source=src) if text.startswith("<") else body.text
            path = path_from_svg(d, scale=body.scale, offset=body.offset, source=src)
        else:
            pts = (points_from_csv_text(body.text, source=src) if body.format == "csv"
                   else points_from_json_text(body.text, source=src))
            pts = pts * body.scale + np.asarray(body.offset, dtype=float)
            path = (SplinePath if body.curve == "spline" else Polyline)(pts)
        return _json(runs.preview(path))

    @app.post("/api/paths", status_code=201, tags=["paths"])
    def save_path(body: PathBody):
        """Save a path; a sketch is stored as drawn, {"polylines": [[[x, y], ...], ...], ...}."""
        path = runs.build_path(body.path)
        data = body.path if "polylines" in body.path else path.to_dict()
        name = _safe_name(body.name or body.path.get("name"), "web path")
        pid = store.save_path(name, data)
        rec = store.get_path(pid)
        return _json({**{k: rec[k] for k in ("id", "name", "version", "created")},
                      "length": runs.preview(path, 2)["length"]}, 201)

    @app.get("/api/paths", tags=["paths"])
    def list_paths():
        return _json(_with_ids("path"))

    def _with_ids(kind):
        out = []
        for row in store.names(kind):
            versions = store.history(kind, row["name"])
            out.append({**row, "id": versions[-1]["id"] if versions else None})
        return out

    @app.get("/api/paths/{path_id}", tags=["paths"])
    def get_path(path_id: StoreId):
        return _json(store.get_path(path_id))

    # ------------------------------------------------------------------ scenarios
    @app.post("/api/scenarios/validate", tags=["scenarios"])
    def validate_scenario(body: ScenarioBody):
        """Check a pick & place scenario's tables with the package's loader
        (``robopt.pickplace.scenario``) against the design given (default: the example arm)."""
        sc, data = _scenario(body)
        return _json({"ok": True, "scenario": data, "place": sc.place_kind, "products": sc.products,
                      "belt_speed": sc.speed, "units": sc.arm.unit_names})

    def _scenario(body: ScenarioBody):
        design = body.design
        if design is None:
            design = runs.examples()["designs"].get("pickplace-arm") or runs.examples()["designs"]["thesis-1984"]
        arm = runs.build_arm(design)
        data = {k: v for k, v in body.scenario.items() if k != "design"}
        return runs.build_scenario(data, arm), data

    @app.post("/api/scenarios", status_code=201, tags=["scenarios"])
    def save_scenario(body: ScenarioBody):
        """Save a scenario (validated as above; its ``design`` key is not stored: a run uses the
        design it is started with)."""
        _sc, data = _scenario(body)
        name = _safe_name(body.name, "web scenario")
        sid = store.save_scenario(name, data)
        rec = store.get_scenario(sid)
        return _json({k: rec[k] for k in ("id", "name", "version", "created")}, 201)

    @app.get("/api/scenarios", tags=["scenarios"])
    def list_scenarios():
        return _json(_with_ids("scenario"))

    @app.get("/api/scenarios/{scenario_id}", tags=["scenarios"])
    def get_scenario(scenario_id: StoreId):
        return _json(store.get_scenario(scenario_id))

    # ------------------------------------------------------------------ saved names: rename, duplicate, delete
    def _name_routes(kinds: str, kind: str):
        def _exists(name):
            if not store.history(kind, name):
                raise _Problem(404, f"no {kind} named {name!r} in the store", "name", name,
                               f"a saved {kind} name (GET /api/{kinds})")

        def _free(new):
            if store.history(kind, new):
                raise _Problem(409, f"a {kind} named {new!r} exists already: choose another name",
                               "new_name", new, f"a name no saved {kind} has")

        def _new(body):
            if body.new_name is None:
                raise InputError("new_name", None, "is required", "request")
            new = body.new_name.strip()
            if not re.fullmatch(r"[\w .,()+\-]{1,120}", new) or not re.search(r"[^\W_]", new):
                raise InputError("new_name", body.new_name, "must be 1 to 120 letters, digits, spaces and "
                                 ". , ( ) + - _ with at least one letter or digit", "request")
            return new

        @app.post(f"/api/{kinds}/rename", tags=[kinds], name=f"rename_{kind}")
        def rename(body: NameBody):
            """Rename every version of a saved name (the runs keep referring to them)."""
            new = _new(body)
            _exists(body.name)
            _free(new)
            n = store.rename(kind, body.name, new)
            return _json({"name": new, "old_name": body.name, "versions": n, **_latest(kind, new)})

        @app.post(f"/api/{kinds}/duplicate", status_code=201, tags=[kinds], name=f"duplicate_{kind}")
        def duplicate(body: NameBody):
            """Copy the latest version of a saved name to a new name (its version 1)."""
            new = _new(body)
            _exists(body.name)
            _free(new)
            src = getattr(store, f"get_{kind}")(body.name)
            new_id = getattr(store, f"save_{kind}")(new, src["data"])
            return _json({"name": new, "from": {"name": src["name"], "version": src["version"]},
                          **_latest(kind, new), "id": new_id}, 201)

        @app.post(f"/api/{kinds}/delete", tags=[kinds], name=f"delete_{kind}")
        def delete(body: NameBody):
            """Delete every version of a saved name; 409 while runs refer to it (delete them first)."""
            _exists(body.name)
            used = store.refs(kind, body.name)
            if used:
                shown = ", ".join(map(str, used[:10])) + (", ..." if len(used) > 10 else "")
                raise _Problem(409, f"{kind} {body.name!r} is used by {len(used)} run(s) ({shown}): "
                                    "delete those runs first", "name", body.name,
                               f"a {kind} no run refers to", runs=used)
            n = store.delete_name(kind, body.name)
            return _json({"name": body.name, "deleted_versions": n})

    def _latest(kind, name):
        v = store.history(kind, name)[-1]
        return {"id": v["id"], "version": v["version"]}

    for _kinds, _kind in (("designs", "design"), ("paths", "path"), ("scenarios", "scenario")):
        _name_routes(_kinds, _kind)

    @app.exception_handler(_Problem)
    async def _problem_exc(request, exc: "_Problem"):
        return _problem(exc.status, exc.message, exc.field, exc.value, exc.allowed, **exc.extra)

    # ------------------------------------------------------------------ unit systems
    @app.post("/api/designs/convert", tags=["designs"])
    async def convert(body: ConvertBody):
        """The design in another unit system (ft-slug-s <-> m-kg-s), values converted."""
        from .units import convert_design, factors
        d = convert_design(body.design, body.units)
        src = runs.build_arm(body.design).units
        return _json({"design": d, "from": src, "to": body.units, "factors": factors(src, body.units)})

    # ------------------------------------------------------------------ jobs
    def _resolve(body: JobBody):
        """Everything a job needs, validated now (422 at submission, never a failed job for bad
        input): the design and path (or scenario) as plain dicts, and the checked params."""
        if body.kind == "animation":   # the MP4 of a stored run: nothing but its id
            params = PARAMS["animation"].model_validate(body.params).model_dump()
            _run_exists(params["run_id"])
            from .media import NO_MOTION_KINDS
            kind = store.get_run(params["run_id"], with_result=False)["kind"]
            if kind in NO_MOTION_KINDS:
                raise InputError("params.run_id", params["run_id"], f"is a {kind} run: only synthesis, plan, "
                                 "max-speed and analysis runs have an arm motion to animate", "request")
            return None, None, params, {"run": f"run {params['run_id']}"}
        if body.design is not None:
            design, dname = body.design, body.design_name
            arm = runs.build_arm(design)
        elif body.design_id is not None:
            rec = store.get_design(body.design_id)
            design, dname = rec["data"], body.design_name or rec["name"]
            arm = runs.build_arm(design, f"design {rec['id']}")
        else:
            raise InputError("design", None, "is required: 'design' (the tables) or 'design_id'", "request")
        path, pdata, pname = None, None, body.path_name
        if body.kind == "study":
            if body.path is not None:
                pdata = body.path
            elif body.path_id is not None:
                pdata = store.get_path(body.path_id)["data"]
            params = PARAMS["study"].model_validate(body.params).model_dump(exclude_none=True)
            from .studies import check
            st = check(body.study, design, pdata)   # 422 at the door: the study, its design and path
            return design, {"text": body.study, "path": pdata}, params, {"study": st.name}
        if body.kind != "pickplace":
            if body.path is not None:
                pdata = body.path
                path = runs.build_path(pdata)
                pname = pname or pdata.get("name")
            elif body.path_id is not None:
                rec = store.get_path(body.path_id)
                pdata, pname = rec["data"], pname or rec["name"]
                path = runs.build_path(pdata, f"path {rec['id']}")
            else:
                raise InputError("path", None, "is required: 'path' or 'path_id'", "request")
        elif body.scenario is None:
            raise InputError("scenario", None, "is required for pick & place", "request")
        params = PARAMS[body.kind].model_validate(body.params).model_dump(exclude_none=True)
        if body.kind in ("plan", "maxspeed") and arm.n < 3:
            raise InputError("link", arm.n, f"{body.kind} needs at least 3 links", "design")
        if body.kind == "synthesize":
            if isinstance(params.get("guess"), list):
                from ..torque import fourier_size
                need = fourier_size(arm.n, params.get("terms", 1))
                if len(params["guess"]) != need:
                    raise InputError("guess", params["guess"], f"needs {need} values (n motors × (1 + 3 × terms))",
                                     "request")
            if params.get("torque_max") is not None:
                params["torque_max"] = runs.torque_vector(params["torque_max"], arm).tolist()
        if body.kind == "plan" and params.get("mode") == "speed" and params.get("speed") is None:
            raise InputError("speed", None, "is required for mode 'speed' (a tool speed > 0)", "request")
        if body.kind in ("plan", "maxspeed"):
            required = body.kind == "maxspeed" or params.get("mode", "time_optimal") == "time_optimal"
            runs.torque_vector(params.get("torque_max"), arm, required=required)
            runs.hold_vector(params.get("hold_deg"), arm)
            if params.get("ramp"):
                from ..paths import ArcLengthTable
                half = 0.5 * ArcLengthTable(path).total
                if params["ramp"] > half:
                    raise InputError("ramp", params["ramp"],
                                     f"must be from 0 to half the path length ({half:.6g})", "request")
        if body.kind == "pickplace":
            runs.build_scenario(body.scenario, arm)  # validate now: 422 at the door, not a failed job
        names = {"design": _safe_name(dname, "") or None, "path": _safe_name(pname, "") or None,
                 "scenario": _safe_name(body.scenario_name, "") or None}
        target = body.scenario if body.kind == "pickplace" else pdata
        return design, target, params, names

    @app.post("/api/jobs", status_code=202, tags=["jobs"])
    def submit(body: JobBody):
        """Queue a run (synthesis, exact plan, max speed, pick & place) in a worker process; follow it
        by server-sent events at GET /api/jobs/{id}/events (or poll GET /api/jobs/{id})."""
        design, target, params, names = _resolve(body)
        label = names.get("path") or names.get("scenario") or names.get("study") or names.get("run") or ""
        try:
            if isolate:
                job = jobs.submit(body.kind, runs.execute, label, process=True,
                                  args=(store_file, body.kind, design, target, params, names))
            else:
                job = jobs.submit(body.kind, lambda job: runs.execute(job, store_file, body.kind, design,
                                                                      target, params, names), label)
        except QueueFull as exc:
            return _problem(429, str(exc), field="jobs", value=jobs.active(),
                            allowed=f"at most {jobs.capacity} queued or running")
        return _json(job.to_dict(), 202, headers={"Location": f"/api/jobs/{job.id}"})

    @app.get("/api/jobs/{job_id}/events", tags=["jobs"])
    async def job_events(request: Request, job_id: StoreId):
        """Server-sent events of one job: ``job`` (the whole job with its history, first),
        ``progress`` ({points: [...], status, elapsed} as they arrive), ``end`` (the final job),
        after which the stream closes."""
        job = _job(job_id)
        return EventSourceResponse(_events(job), ping=10, send_timeout=5,
                                   headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})

    @app.get("/api/jobs", tags=["jobs"])
    async def list_jobs():
        return _json([j.to_dict(history=False) for j in jobs.list()])

    def _job(job_id: int):
        job = jobs.get(job_id)
        if job is None:
            raise InputError("job", job_id, "no such job (finished jobs are kept for a while)", "request")
        return job

    @app.get("/api/jobs/{job_id}", tags=["jobs"])
    async def get_job(job_id: StoreId, since: int = Query(0, ge=-ID_MAX, le=ID_MAX)):
        d = _job(job_id).to_dict()
        d["history"] = d["history"][max(0, since):] if since < len(d["history"]) else []
        return _json(d)

    @app.post("/api/jobs/{job_id}/cancel", tags=["jobs"])
    async def cancel_job(job_id: StoreId):
        _job(job_id)
        return _json(jobs.cancel(job_id).to_dict(history=False))

    @app.delete("/api/jobs/{job_id}", tags=["jobs"])
    async def delete_job(job_id: StoreId):
        return await cancel_job(job_id)

    # ------------------------------------------------------------------ runs
    @app.get("/api/runs", tags=["runs"])
    def list_runs(kind: str | None = Query(None, max_length=40), limit: int = Query(50, ge=1, le=ID_MAX)):
        if kind is not None and not re.fullmatch(r"[a-z_]{1,40}", kind):
            raise InputError("kind", kind, "must be a run kind such as synthesize, plan, maxspeed, pickplace",
                             "request")
        limit = min(limit, 500)
        if kind is None:
            return _json(store.list_runs(None, limit=limit))
        found = [r for k in run_kind_aliases(kind) for r in store.list_runs(k, limit=limit)]
        return _json(sorted(found, key=lambda r: -r["id"])[:limit])

    @app.post("/api/runs/compare", tags=["runs"])
    def compare_runs(body: CompareBody):
        """Two to eight runs side by side: every field per run (``fields``, ``differ``: the store's
        compare) and per run its curves and key figures (``views``) for the page's overlay."""
        if len(set(body.ids)) != len(body.ids):
            raise InputError("ids", body.ids, "must be different run ids", "request")
        for i in body.ids:
            _run_exists(i)
        from .compare import compare_runs as view
        return _json(view(store, body.ids))

    def _run_exists(run_id):
        try:
            store.get_run(run_id, with_result=False)
        except InputError:
            raise _Problem(404, f"no run {run_id} in the store", "run", run_id, "a run id (GET /api/runs)") from None

    @app.delete("/api/runs/{run_id}", tags=["runs"])
    def delete_run(run_id: StoreId):
        """Delete a run and its result (its design, path and scenario stay)."""
        _run_exists(run_id)
        store.delete_run(run_id)
        from .media import mp4_file
        mp4_file(store.path, run_id).unlink(missing_ok=True)
        return _json({"deleted": int(run_id)})

    @app.get("/api/runs/{run_id}/animation.mp4", tags=["runs"])
    def run_mp4(run_id: StoreId):
        """The run's animation as MP4 once a job of kind ``animation`` made it (else 404)."""
        from .media import mp4_file
        f = mp4_file(store.path, run_id)
        if not f.is_file():
            _run_exists(run_id)
            raise _Problem(404, f"run {int(run_id)} has no MP4 yet: POST /api/jobs "
                                f"{{\"kind\": \"animation\", \"params\": {{\"run_id\": {int(run_id)}}}}} makes it",
                           "run", run_id, "a run whose animation job is done")
        return FileResponse(f, media_type="video/mp4",
                            headers={"Content-Disposition": f'attachment; filename="robopt-run-{int(run_id)}.mp4"'})

    @app.get("/api/runs/{run_id}", tags=["runs"])
    def get_run(run_id: StoreId):
        return _json(store.get_run(run_id))

    @app.get("/api/runs/{run_id}/download", tags=["runs"])
    def download_run(run_id: StoreId):
        """The whole run record as a JSON file named by its id (robopt-run-<id>.json)."""
        rec = store.get_run(run_id)
        return _json(rec, headers={"Content-Disposition": f'attachment; filename="robopt-run-{int(run_id)}.json"'})

    return app
