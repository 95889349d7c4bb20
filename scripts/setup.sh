#!/usr/bin/env bash
# Create .venv and install reachavoid from the lock: every package, direct and
# transitive, tools included, at the exact version and hash of requirements/lock.txt.
# TuLiP 1.4.0 is an sdist whose build imports pkg_resources, so it is built
# without isolation against the locked setuptools<81, and installed without its
# `omega<0.4.0` pin because we use omega 0.4.0 (requirements/tulip.txt).
# `make upgrade` refreshes the lock (requirements/*.in -> lock.txt) and runs the suite.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if ! command -v dot >/dev/null 2>&1; then
    echo "setup: installing Debian's graphviz (for dot)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq && $SUDO apt-get install -y -qq graphviz >/dev/null
fi
# the viewer's browser tests (tests/test_view_browser.py) drive Debian's chromium; without
# it they are skipped with that reason, so a failed install does not stop the setup
if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ]; then
    echo "setup: installing Debian's chromium and chromium-driver (for the viewer's browser tests)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null; } \
        || { [ "${CI:-}" != true ] || { echo "setup: CI needs chromium (apt-get failed)" >&2; exit 1; }
             echo "setup: warning: chromium not installed; the browser tests will be skipped" >&2; }
fi
[ -x .venv/bin/python ] || "$PY" -m venv .venv
VPIP=".venv/bin/python -m pip"
# this machine's pip configuration may name local indexes that do not exist
exec 2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
export PIP_DISABLE_PIP_VERSION_CHECK=1
$VPIP install -q --require-hashes --no-deps -r requirements/lock.txt
$VPIP install -q --require-hashes --no-deps --no-build-isolation -r requirements/tulip.txt
$VPIP install -q --no-build-isolation --no-deps -e .
# TuLiP's omega<0.4 pin is the one known conflict; any other is an error.
conflicts=$($VPIP check 2>&1 | grep -v -e "^tulip 1.4.0 has requirement omega<0.4.0" -e "^No broken requirements" || true)
if [ -n "$conflicts" ]; then
    echo "setup: the installed packages do not satisfy each other: $conflicts" >&2; exit 1
fi
.venv/bin/python -c "import dd.cudd, omega, tulip, polytope, cvxpy" \
    || { echo "setup: dependency import check failed" >&2; exit 1; }
touch .venv/.installed
echo "setup: done (.venv, from requirements/lock.txt)"
