"""Helpers of the viewer's tests: a viewer served in a thread, and plain HTTP requests to it."""

from __future__ import annotations

import json
import threading
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from reachavoid.specfile import load_spec
from reachavoid.view.app import TOKEN_HEADER, build_app
from reachavoid.view.server import listen
from reachavoid.view.session import Session

TOKEN = "test-token-0123456789"


@contextmanager
def served(spec: str, save_dir: Path) -> Iterator[tuple[str, Session]]:
    """``(base URL, session)`` of a viewer of ``spec`` on a free port of 127.0.0.1, in a thread."""
    import uvicorn

    session = Session(load_spec(spec), origin=spec, save_dir=save_dir)
    sock = listen("127.0.0.1", 0)
    server = uvicorn.Server(uvicorn.Config(build_app(session, TOKEN), log_level="error", lifespan="off"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{sock.getsockname()[1]}", session
    finally:
        server.should_exit = True
        thread.join(10)
        sock.close()


def request(url: str, body: Any = None, token: str | None = TOKEN, raw: bytes | None = None,
            method: str | None = None) -> tuple[int, str, bytes]:
    """``(status, content type, body)`` of one request (the token in the header unless None)."""
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    req = urllib.request.Request(url, data=data, method=method or ("POST" if data is not None else "GET"))
    if token is not None:
        req.add_header(TOKEN_HEADER, token)
    if data is not None:
        req.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, r.headers.get("content-type", ""), r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers.get("content-type", ""), e.read()


def ready(base: str) -> dict[str, Any]:
    """The status once the scenario is solved (waits for the solver thread by polling)."""
    import time

    for _ in range(1200):
        status, _, body = request(base + "/api/status")
        data = json.loads(body)
        if data["status"] != "solving":
            return data
        time.sleep(0.05)
    raise AssertionError("the viewer did not finish solving in a minute")
