#!/usr/bin/env bash
# Create .venv and install reachavoid with its real dependencies.
# TuLiP 1.4.0 is an sdist whose build imports pkg_resources, so it is built
# without isolation against setuptools<81; it is installed without its
# `omega<0.4.0` pin because we use omega 0.4.0 (see README, "omega version").
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if ! command -v dot >/dev/null 2>&1; then
    echo "setup: installing Debian's graphviz (for dot)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq && $SUDO apt-get install -y -qq graphviz >/dev/null
fi
[ -x .venv/bin/python ] || "$PY" -m venv .venv
VPIP=".venv/bin/python -m pip"
$VPIP install -q --upgrade pip 'setuptools<81' wheel
$VPIP install -q 'dd==0.6.0' 'omega==0.4.0' 'polytope>=0.2.5' 'cvxpy>=1.5' numpy scipy \
    networkx matplotlib graphviz pillow shapely
$VPIP install -q --no-build-isolation --no-deps 'tulip==1.4.0'
$VPIP install -q pytest pytest-xdist hypothesis ruff mypy gr1py nbclient nbformat nbconvert ipykernel pdoc
# The [sweep] extra: Dask, its dashboard (bokeh), Parquet (pyarrow), for reachavoid sweep.
$VPIP install -q 'dask>=2024.1' 'distributed>=2024.1' 'pyarrow>=14' 'bokeh>=3.1' psutil
$VPIP install -q --no-build-isolation --no-deps -e .
.venv/bin/python -c "import dd.cudd, omega, tulip, polytope, cvxpy" \
    || { echo "setup: dependency import check failed" >&2; exit 1; }
touch .venv/.installed
echo "setup: done (.venv)"
