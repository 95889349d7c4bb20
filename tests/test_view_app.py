"""The viewer's server without a browser: the token check, the JSON errors, edits, saved specs, the CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from view_server import TOKEN, ready, request, served

from reachavoid.specfile import load_spec
from reachavoid.view.specfile import spec_text

ROOT = Path(__file__).resolve().parents[1]
SPEC = "specs/warehouse_obstacles.py"


@pytest.fixture(scope="module")
def viewer(tmp_path_factory):
    folder = tmp_path_factory.mktemp("saved")
    with served(SPEC, folder) as (base, session):
        ready(base)
        yield base, session, folder


PATHS = [("GET", "/"), ("GET", "/static/view.js"), ("GET", "/api/status"), ("POST", "/api/region"),
         ("POST", "/api/step"), ("POST", "/api/edit"), ("POST", "/api/save"), ("GET", "/api/automaton.svg"),
         ("GET", "/no/such/page")]


@pytest.mark.parametrize("method,path", PATHS)
@pytest.mark.parametrize("token", [None, "", "wrong", TOKEN[:-1], TOKEN + "x"])
def test_every_request_without_the_token_is_refused(viewer, method, path, token) -> None:
    base, session, folder = viewer
    before = session.generation
    body = {"changes": {"objective": "paper"}, "name": "x"} if method == "POST" else None
    status, kind, data = request(base + path, body, token=token, method=method)
    assert status == 403 and "json" in kind
    assert json.loads(data)["error"].startswith("forbidden")
    assert session.generation == before and not list(folder.iterdir())  # nothing was done


def test_the_token_in_the_url_or_the_header_is_let_in(viewer) -> None:
    base = viewer[0]
    assert request(base + "/api/status")[0] == 200
    status, kind, page = request(f"{base}/?token={TOKEN}", token=None)
    assert status == 200 and "html" in kind and TOKEN.encode() in page
    assert request(f"{base}/static/view.js?token={TOKEN}", token=None)[0] == 200


BAD = [("/api/region", b"{not json", 400, "not JSON"), ("/api/region", b"[1, 2]", 400, "JSON object"),
       ("/api/region", b'{"attacker": "P99"}', 400, "unknown cell"),
       ("/api/region", b'{"attacker": 3}', 400, "non-empty string"),
       ("/api/step", b'{"attacker": "P51", "defenders": ["P36"], "toward": "north"}', 400, "point"),
       ("/api/step", b'{"attacker": "P11", "defenders": ["P41"], "toward": [0, 0]}', 400, "does not win"),
       ("/api/edit", b'{"changes": {"rows": 9}}', 400, "cannot edit rows"),
       ("/api/edit", b'{"changes": {"target": "P99"}}', 400, "P99"),
       ("/api/edit", b'{"changes": {"objective": "win"}}', 400, "objective"),
       ("/api/save", b'{"name": "../evil"}', 400, "identifier"),
       ("/api/region", b"x" * (2 << 20), 413, "at most")]


@pytest.mark.parametrize("path,raw,status,words", BAD, ids=[f"{p}-{w}" for p, _, _, w in BAD])
def test_malformed_requests_get_a_4xx_json_message(viewer, path, raw, status, words) -> None:
    base, session, _ = viewer
    before = session.generation
    got, kind, body = request(base + path, raw=raw)
    assert got == status and "json" in kind, body[:200]
    msg = json.loads(body)["error"]
    assert words in msg and "Traceback" not in msg
    assert session.generation == before


@pytest.mark.parametrize("method,path,status", [("GET", "/api/region", 405), ("GET", "/nothing", 404),
                                                ("GET", "/static/secret.py", 404)])
def test_wrong_routes_get_json(viewer, method, path, status) -> None:
    got, kind, body = request(viewer[0] + path, method=method)
    assert got == status and "json" in kind and json.loads(body)["error"]


def test_save_writes_a_spec_that_loads_back_and_never_overwrites_a_foreign_file(viewer) -> None:
    base, session, folder = viewer
    status, _, body = request(base + "/api/save", {"name": "mine"})
    assert status == 200
    path = Path(json.loads(body)["saved"])
    assert path == (folder / "mine.py").resolve()
    assert load_spec(path) == session.scenario  # the test executes it; the viewer never does
    assert request(base + "/api/save", {"name": "mine"})[0] == 200  # its own file: overwritten
    (folder / "theirs.py").write_text("raise SystemExit('never run')\n")
    status, _, body = request(base + "/api/save", {"name": "theirs"})
    assert status == 400 and "not written by this viewer" in json.loads(body)["error"]
    assert (folder / "theirs.py").read_text() == "raise SystemExit('never run')\n"


def test_spec_text_is_literals_only() -> None:
    import ast

    for path in sorted((ROOT / "specs").glob("*.py")):
        tree = ast.parse(spec_text(load_spec(path), str(path)))
        call = tree.body[-1].value
        assert isinstance(call, ast.Call)
        for kw in call.keywords:  # every value is a literal, or an arena of literals
            value = kw.value.keywords if isinstance(kw.value, ast.Call) else [kw]
            for v in value:
                ast.literal_eval(v.value)


def test_an_edit_is_solved_and_served(tmp_path) -> None:
    with served("specs/example1.py", tmp_path) as (base, session):
        first = ready(base)
        assert first["scene"]["realizable"] is False
        status, _, _ = request(base + "/api/edit", {"changes": {"objective": "reach-avoid", "stay": False,
                                                                "game_stay": False}})
        assert status == 200
        after = ready(base)
        assert after["generation"] == first["generation"] + 1
        assert after["scene"]["realizable"] is True  # the semantics of the paper's Fig. 4 (specs/example1.py)
        assert session.scenario.objective == "reach-avoid" and session.scenario.stay is False


def _cli(*args: str, **kw) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "reachavoid.cli", "view", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.parametrize("args,words", [(["specs/nothing.py"], "nothing.py"),
                                        ([SPEC, "--port", "70000"], "--port"),
                                        ([SPEC, "--host", "no.such.host.invalid"], "--host"),
                                        ([SPEC, "--save-dir", "no/such/dir"], "--save-dir"),
                                        ([SPEC, "--port", "x"], "invalid int")])
def test_bad_input_exits_2_with_one_line(args, words) -> None:
    out, err = _cli(*args).communicate(timeout=60)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reachavoid: error:") and words in lines[0], err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_stops_it_cleanly(sig) -> None:
    p = _cli(SPEC, "--no-browser")
    line = p.stdout.readline()
    assert line.startswith("reachavoid view: http://127.0.0.1:") and "?token=" in line
    url = line.split(": ", 1)[1].strip()
    base = url.split("/?")[0]
    assert request(base + "/api/status", token=None)[0] == 403
    assert request(url, token=None)[0] == 200
    p.send_signal(sig)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    assert err.strip() == "reachavoid view: stopped"


def test_a_continuous_edit_moves_the_obstacle_target_start_and_radius(tmp_path) -> None:
    with served("specs/continuous_box.py", tmp_path) as (base, session):
        first = ready(base)
        moved = [[x + 1.0, y - 2.0] for x, y in first["scene"]["obstacles"][0]]
        changes = {"obstacles": [moved], "target": [8.0, 8.0], "capture_radius": 0.8, "attacker": [1.5, 1.0],
                   "resolution": 24}
        assert request(base + "/api/edit", {"changes": changes})[0] == 200
        after = ready(base)["scene"]
        assert after["obstacles"] == [moved] and after["target"]["centre"] == [8.0, 8.0]
        assert after["capture_radius"] == 0.8 and after["attacker"] == [1.5, 1.0]
        status, _, body = request(base + "/api/edit", {"changes": {"capture_radius": -1}})
        assert status == 400 and "capture_radius" in json.loads(body)["error"]
        status, _, body = request(base + "/api/save", {"name": "moved"})
        assert status == 200 and load_spec(tmp_path / "moved.py") == session.scenario


def test_a_grid_edit_toggles_obstacles(tmp_path) -> None:
    with served(SPEC, tmp_path) as (base, session):
        ready(base)
        assert request(base + "/api/edit", {"changes": {"obstacles": ["P23", "P33"]}})[0] == 200
        scene = ready(base)["scene"]
        assert scene["obstacle_names"] == ["P23", "P33"] and len(scene["cells"]) == 34
        status, _, body = request(base + "/api/edit", {"changes": {"obstacles": ["P26"]}})  # the target
        assert status == 400, body


@pytest.mark.parametrize("code,want", [
    ("from reachavoid.cli.parser import _parser; _parser().parse_args(['view', 'x.py'])", "[]"),
    ("import reachavoid.view.app", "['anyio', 'starlette']"),  # the probe sees them when they load
])
def test_the_parser_does_not_import_the_web_libraries(code: str, want: str) -> None:
    probe = f"import sys; {code}; " + \
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'starlette', 'uvicorn', 'anyio'}))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.stdout.strip() == want
