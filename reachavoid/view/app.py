"""The viewer's HTTP application (starlette): the page, the JSON routes, the token check.

Every request must carry the session's token, as ``?token=...`` in the URL or in the
``X-Reachavoid-Token`` header; any other is refused with 403 before it reaches a route.
Every answer that is not the page or its files is JSON. A bad request gets a 4xx with
``{"error": "..."}``: 400 for a malformed body or a value the game refuses, 404, 405,
413 for a body over :data:`MAX_BODY` bytes, 503 while the scenario is being solved; an
unexpected failure gets 500 with one line, never a traceback.
"""

from __future__ import annotations

import hmac
import json
from importlib import resources
from typing import Any

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route
from starlette.types import ASGIApp, Receive, Scope, Send

from reachavoid.common.errors import ReachAvoidError, SpecError
from reachavoid.view.session import NotReady, Session

__all__ = ["MAX_BODY", "TOKEN_HEADER", "STATIC", "build_app"]

MAX_BODY = 1 << 20
TOKEN_HEADER = "x-reachavoid-token"
#: The page's files, by the name under which they are served.
STATIC = {"view.js": "application/javascript", "view.css": "text/css"}


class TokenGate:
    """ASGI middleware: refuse (403, JSON) every HTTP request without the right token."""

    def __init__(self, app: ASGIApp, token: str) -> None:
        self.app, self.token = app, token.encode()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        req = Request(scope)
        given = req.headers.get(TOKEN_HEADER) or req.query_params.get("token") or ""
        if not hmac.compare_digest(given.encode(), self.token):
            why = "no token" if not given else "wrong token"
            resp = JSONResponse({"error": f"forbidden: {why} (open the URL that `reachavoid view` printed)"},
                                status_code=403)
            await resp(scope, receive, send)
            return
        await self.app(scope, receive, send)


def _error(code: int, msg: str, **more: Any) -> JSONResponse:
    return JSONResponse({"error": msg, **more}, status_code=code)


async def _body(req: Request) -> dict[str, Any]:
    """The request's JSON object (400 when it is not one, 413 when too large)."""
    parts, size = [], 0
    async for chunk in req.stream():  # read to the end (a reset connection would hide the answer)
        size += len(chunk)
        if size <= MAX_BODY:
            parts.append(chunk)
        elif size > 64 * MAX_BODY:
            break
    if size > MAX_BODY:
        raise HTTPException(413, f"the body must be at most {MAX_BODY} bytes")
    raw = b"".join(parts)
    try:
        data = json.loads(raw or b"{}")
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise HTTPException(400, f"the body is not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise HTTPException(400, "the body must be a JSON object")
    return data


def _guarded(answer: Any) -> Response:
    """``answer()``, or a 500 with one line for an unexpected failure (SpecError stays a 400)."""
    try:
        return answer()
    except (SpecError, HTTPException, NotReady):
        raise
    except Exception as exc:  # noqa: BLE001 - the client gets one line, the server goes on
        kind = type(exc).__name__ if isinstance(exc, (ReachAvoidError, OSError)) else "internal error"
        return _error(500, f"{kind}: {exc}".splitlines()[0])


def _static(name: str) -> bytes:
    return resources.files("reachavoid.view").joinpath("static", name).read_bytes()


def build_app(session: Session, token: str) -> ASGIApp:
    """The application of one session, behind its token gate."""

    async def page(req: Request) -> Response:
        html = _static("index.html").decode().replace("{{TOKEN}}", token)
        return Response(html, media_type="text/html", headers={"Cache-Control": "no-store"})

    async def static(req: Request) -> Response:
        name = req.path_params["name"]
        if name not in STATIC:
            raise HTTPException(404, f"no file {name!r}")
        return Response(_static(name), media_type=STATIC[name])

    async def status(req: Request) -> Response:
        return JSONResponse(session.status())

    def query(method: str):
        async def route(req: Request) -> Response:
            body = await _body(req)
            model = session.model()
            with session.lock:
                return _guarded(lambda: JSONResponse(getattr(model, method)(body)))

        return route

    async def automaton(req: Request) -> Response:
        model = session.model()
        if not hasattr(model, "automaton_svg"):
            raise HTTPException(404, "this game has no automaton picture")
        with session.lock:
            return _guarded(lambda: Response(model.automaton_svg(), media_type="image/svg+xml"))

    async def edit(req: Request) -> Response:
        return JSONResponse(session.edit((await _body(req)).get("changes")))

    async def save(req: Request) -> Response:
        name = (await _body(req)).get("name")
        return _guarded(lambda: JSONResponse(session.save(name)))

    routes = [Route("/", page), Route("/static/{name}", static), Route("/api/status", status),
              Route("/api/region", query("region"), methods=["POST"]),
              Route("/api/step", query("step"), methods=["POST"]),
              Route("/api/automaton.svg", automaton), Route("/api/edit", edit, methods=["POST"]),
              Route("/api/save", save, methods=["POST"])]
    return TokenGate(Starlette(routes=routes, exception_handlers=_handlers()), token)


def _handlers() -> dict[Any, Any]:
    async def http(req: Request, exc: Exception) -> Response:
        assert isinstance(exc, HTTPException)
        return _error(exc.status_code, str(exc.detail))

    async def spec(req: Request, exc: Exception) -> Response:
        return _error(400, str(exc), field=getattr(exc, "field", None))

    async def not_ready(req: Request, exc: Exception) -> Response:
        assert isinstance(exc, NotReady)
        if exc.error is not None:
            return _error(409, f"the scenario could not be solved: {exc.error}")
        return _error(503, "solving: ask again in a moment", status="solving")

    async def internal(req: Request, exc: Exception) -> Response:
        kind = "internal error" if not isinstance(exc, ReachAvoidError) else type(exc).__name__
        return _error(500, f"{kind}: {exc}".splitlines()[0])

    return {HTTPException: http, SpecError: spec, NotReady: not_ready, Exception: internal}
