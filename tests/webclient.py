"""Shared by the web tests: an app client on the loopback host, and the job poller.

Not a test module (no ``test_`` prefix); the web test modules import it by name, as
test_web_jobs did with test_web_api's poller.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

from fastapi.testclient import TestClient

from robopt.web import create_app


@contextmanager
def loopback_client(store, **app_options):
    """A TestClient of ``create_app(store, **app_options)`` addressed as 127.0.0.1 (the Host
    check admits loopback names only); server exceptions become 500 answers, not raises."""
    app = create_app(store, **app_options)
    with TestClient(app, raise_server_exceptions=False, base_url="http://127.0.0.1:8000") as c:
        yield c


def wait(client, job_id, timeout=60):
    """Poll ``/api/jobs/{id}`` until the job is no longer queued or running; its record."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        j = client.get(f"/api/jobs/{job_id}").json()
        if j["status"] not in ("queued", "running"):
            return j
        time.sleep(0.05)
    raise AssertionError(f"job {job_id} still {j['status']} after {timeout} s")
