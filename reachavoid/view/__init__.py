"""``reachavoid view SPEC``: the games in a browser (docs/viewer.md).

A small ASGI application (starlette, served by uvicorn) on 127.0.0.1 with a random
token in its URL. The modules keep the one-way flow of the rest of the tool:

- :mod:`reachavoid.view.common`: the three region codes and the checks of request values;
- :mod:`reachavoid.view.grid_model`, :mod:`reachavoid.view.continuous_model`: one game
  each (solve, the region slice for the attacker's position, one step of a play);
- :mod:`reachavoid.view.session`: the loaded game, solved in the background, and its edits;
- :mod:`reachavoid.view.specfile`: the spec file the viewer writes (literal values only);
- :mod:`reachavoid.view.app`: the HTTP routes, the token check and the JSON errors;
- :mod:`reachavoid.view.server`: the command (port, URL, browser, Ctrl-C);
- ``static/``: the page (one canvas and plain JavaScript).
"""
