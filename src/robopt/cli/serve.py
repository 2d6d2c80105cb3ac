"""robopt serve: the local web app — sketchpad, design form, runs with live progress, slides."""

from __future__ import annotations

import ipaddress
import os

from ..errors import InputError

NAME = "serve"
HELP = ("Start the local web app (JSON API with OpenAPI at /docs, the CAD page at /), backed by the "
        "project store. Listens on loopback unless --host says otherwise.")
EXAMPLE = "robopt serve --port 8000 --store results/demo/robopt.db"


def register(p):
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1, loopback only)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    p.add_argument("--store", metavar="PATH", default=None,
                   help="project store file (default $ROBOPT_STORE or robopt.db)")
    p.add_argument("--workers", type=int, default=2, help="jobs run at once (1 to 2, default 2)")
    p.add_argument("--queue", type=int, default=4, help="jobs waiting at most (default 4; 429 beyond)")
    p.add_argument("--allow-host", metavar="NAME", action="append", default=[],
                   help="also serve requests whose Host header names NAME (repeatable; by default only "
                        "127.0.0.1, localhost, [::1] and the --host given: the DNS rebinding defence)")


def run(args) -> int:
    if not 1 <= args.port <= 65535:
        raise InputError("--port", args.port, "must be from 1 to 65535", "command line")
    if not 1 <= args.workers <= 2:
        raise InputError("--workers", args.workers, "must be 1 or 2", "command line")
    if not 0 <= args.queue <= 100:
        raise InputError("--queue", args.queue, "must be from 0 to 100", "command line")
    from ..web.app import host_name
    for name in args.allow_host:
        if not name or len(name) > 253 or not all(c.isalnum() or c in ".-:[]_" for c in name):
            raise InputError("--allow-host", name, "must be a host name or address (letters, digits, . - : [ ])",
                             "command line")
    try:
        loopback = ipaddress.ip_address(args.host).is_loopback
    except ValueError:
        loopback = args.host == "localhost"
    import uvicorn

    from ..store import default_path
    from ..web import create_app
    from ..store import StoreError
    store = args.store or default_path()
    try:
        app = create_app(store, workers=args.workers, max_queued=args.queue,
                         allow_hosts=[host_name(args.host), *(host_name(n) for n in args.allow_host)])
    except StoreError as exc:
        raise InputError("--store", store, str(exc), "command line") from None
    import socket
    try:  # bind once before announcing the address (a bad host or a busy port: exit 2)
        with socket.create_server((args.host, args.port)):
            pass
    except OSError as exc:
        raise InputError("--host/--port", f"{args.host}:{args.port}",
                         f"cannot listen there ({exc.strerror or exc})", "command line") from None
    print(f"robopt serve: http://{args.host}:{args.port}/  (API docs /docs; store {os.path.abspath(store)})")
    if not loopback:
        print("robopt serve: warning: listening beyond loopback; the app has no authentication")
    # SIGTERM/Ctrl-C: open connections (event streams) get 1 s, then the workers are terminated
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning", timeout_graceful_shutdown=1)
    return 0
