"""``reachavoid view SPEC [--host H] [--port P] [--no-browser] [--save-dir DIR]``: serve the viewer.

The spec is loaded as every command loads it (:func:`reachavoid.grid.model.scenario.load_spec`),
the socket is bound and listening before the URL is printed, and the scenario is
solved in the background while the page loads. The URL carries a random token
(:func:`secrets.token_urlsafe`); the server answers nothing without it. Ctrl-C (or
SIGTERM) stops the server and the command exits with status 0.
"""

from __future__ import annotations

import argparse
import signal
import socket
import sys
import threading
from pathlib import Path
from typing import Any

from reachavoid.common.errors import SpecError

__all__ = ["add_parser", "command", "listen"]

_CLI = "<command line>"


class _Stopped(Exception):
    """SIGTERM, once uvicorn has shut down."""


def _stop(signum: int, frame: Any) -> None:
    raise _Stopped


def add_parser(sub: Any) -> None:
    """The ``view`` subcommand's options."""
    v = sub.add_parser("view", help="the game in a browser: regions, plays against the strategy, edits "
                                    "(docs/viewer.md)")
    v.add_argument("spec", help="a spec file, e.g. specs/example1.py")
    v.add_argument("--host", default="127.0.0.1", help="the address to listen on (default 127.0.0.1: "
                                                       "this machine only)")
    v.add_argument("--port", type=int, default=0, help="the port (default: a free one)")
    v.add_argument("--no-browser", dest="browser", action="store_false",
                   help="only print the URL (default: also open it in a browser)")
    v.add_argument("--save-dir", dest="save_dir", default=".", metavar="DIR",
                   help="where 'Save spec' writes <name>.py (default: the current folder)")
    v.set_defaults(func=command)


def listen(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (port 0: a free one); bad values are SpecErrors."""
    if not 0 <= port <= 65535:
        raise SpecError(f"must be a port number from 0 to 65535, got {port}", source=_CLI, field="--port")
    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
        sock = socket.socket(family, socket.SOCK_STREAM)
    except (OSError, UnicodeError) as exc:
        raise SpecError(f"cannot listen on {host!r}: {exc}", source=_CLI, field="--host") from None
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(128)
    except OSError as exc:
        sock.close()
        raise SpecError(f"cannot listen on {host}:{port}: {exc.strerror or exc}", source=_CLI,
                        field="--port") from None
    return sock


def _url(sock: socket.socket, token: str) -> str:
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/?token={token}"


def command(args: argparse.Namespace) -> int:
    """Serve the viewer until Ctrl-C (module docstring)."""
    import secrets

    from reachavoid.overrides import apply_overrides
    from reachavoid.specfile import load_spec

    save_dir = Path(args.save_dir)
    if not save_dir.is_dir():
        raise SpecError(f"{args.save_dir!r} is not a folder", source=_CLI, field="--save-dir")
    sc = apply_overrides(load_spec(args.spec), getattr(args, "set", None) or [])
    sock = listen(args.host, args.port)
    import uvicorn

    from reachavoid.view.app import build_app
    from reachavoid.view.session import Session

    token = secrets.token_urlsafe(24)
    app = build_app(Session(sc, origin=str(args.spec), save_dir=save_dir.resolve()), token)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off",
                                           timeout_graceful_shutdown=1))
    url = _url(sock, token)
    print(f"reachavoid view: {url}\n  serving {args.spec} on {args.host} (Ctrl-C stops it)", flush=True)
    if args.browser:
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGTERM, _stop) if main else None  # uvicorn restores it, raises it again
    try:
        server.run(sockets=[sock])
    except (KeyboardInterrupt, _Stopped):  # the signal uvicorn caught, raised after its clean shutdown
        pass
    finally:
        if main:
            signal.signal(signal.SIGTERM, old)
        sock.close()
    print("reachavoid view: stopped", file=sys.stderr)
    return 0
