# reachavoid: make synth SPEC=example1 | make test
SPEC ?= example1
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PY := .venv/bin/python
RA := $(PY) -m reachavoid.cli
STAMP := .venv/.installed
BENCH_STAMP := .venv/.bench-installed

.PHONY: setup synth matrix games simulate view notebooks docs test test-all lint pytest pytest-all fuzz lock upgrade bench bench-quick bench-teams clean

$(STAMP): pyproject.toml scripts/setup.sh requirements/lock.txt requirements/tulip.txt
	bash scripts/setup.sh

setup: $(STAMP)

synth: $(STAMP)
	$(RA) synth specs/$(SPEC).py --out build/$(SPEC)

matrix: $(STAMP)
	$(RA) matrix specs/$(SPEC).py

games: $(STAMP)
	$(RA) games specs/$(SPEC).py --table build/$(SPEC)/games.csv

simulate: $(STAMP)
	$(RA) simulate specs/$(SPEC).py --out build/$(SPEC)

# the game in a browser (docs/viewer.md): prints a URL with its token; Ctrl-C stops it
view: $(STAMP)
	$(RA) view specs/$(SPEC).py

# a parameter study on a local Dask cluster (resumable: run it again to finish an interrupted one)
.PHONY: sweep-example
sweep-example: $(STAMP)
	$(RA) sweep specs/sweeps/speed_ratio.py --out build/sweeps/speed_ratio
	$(RA) sweep specs/sweeps/continuous_speed_ratio.py --out build/sweeps/continuous_speed_ratio

notebooks: $(STAMP)
	$(PY) -m reachavoid.cli.notebooks notebooks build/notebooks

# The site (MkDocs, strict: a broken link or anchor fails; no -q, which hides the warnings
# strict counts) into build/site, then the API reference (pdoc) into build/site/api.
docs: $(STAMP)
	$(PY) scripts/architecture.py --write
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict --site-dir build/site
	$(PY) scripts/build_docs.py build/site/api

lint: $(STAMP)
	$(PY) -m ruff check reachavoid tests specs bench
	$(PY) -m mypy

# make test: the fast suite (no test marked slow), deterministic, a few minutes on 2 cores.
# make test-all: the same plus the slow differential and closed-loop tests (what CI runs).
pytest: $(STAMP)
	$(PY) -m pytest -q -n 2 -m "not slow"

pytest-all: $(STAMP)
	$(PY) -m pytest -q -n 2

test: lint pytest

test-all: lint pytest-all

# Every property test with fresh random draws for FUZZ_MINUTES; failures are saved
# to tests/fuzz_regressions.json and replayed by make test from then on.
FUZZ_MINUTES ?= 30
fuzz: $(STAMP)
	$(PY) scripts/fuzz.py --minutes $(FUZZ_MINUTES)

# The lock: requirements/*.in -> requirements/lock.txt (exact versions and hashes).
# `make upgrade` moves every package to its newest release, reinstalls and runs the suite.
UV := $(PY) -m uv
LOCK_FLAGS := --generate-hashes --python-version 3.11 --python-platform x86_64-manylinux_2_28 \
	--custom-compile-command "make lock"
lock: $(STAMP)
	$(UV) pip compile requirements/dev.in $(LOCK_FLAGS) -o requirements/lock.txt
	$(UV) pip compile requirements/bench.in $(LOCK_FLAGS) -o requirements/bench.txt

upgrade: $(STAMP)
	$(UV) pip compile requirements/dev.in $(LOCK_FLAGS) --upgrade -o requirements/lock.txt
	$(UV) pip compile requirements/bench.in $(LOCK_FLAGS) --upgrade -o requirements/bench.txt
	bash scripts/setup.sh
	$(MAKE) test

# The [bench] extra (hj_reachability with jax, the continuous game's numerical baseline)
# is installed only for the benchmarks, so that setup stays fast.
$(BENCH_STAMP): $(STAMP) requirements/bench.txt
	$(PY) -m pip install -q --require-hashes --no-deps -r requirements/bench.txt
	touch $(BENCH_STAMP)

# SLUGS=/path/to/slugs (built from its sources, with its tools/ folder): the random set against slugs.
SLUGS ?=
# What the run prints is also written to docs/bench-last.md (bench/page.py), with the machine and load.
BENCH_LOG := build/bench/output.txt
bench: $(BENCH_STAMP)
	$(PY) bench/page.py start $(BENCH_LOG) make bench
	$(PY) bench/run.py 2>&1 | tee -a $(BENCH_LOG)
	SLUGS="$(SLUGS)" $(PY) bench/slugs.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/controller.py specs/example1.py specs/hexagon.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/continuous.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/continuous_vs_hj.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/teams.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/memory.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/view_startup.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/page.py finish $(BENCH_LOG) docs/bench-last.md

bench-teams: $(STAMP)
	$(PY) bench/teams.py --long

bench-quick: $(BENCH_STAMP)
	$(PY) bench/page.py start $(BENCH_LOG) make bench-quick
	$(PY) bench/run.py --quick 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/controller.py specs/example1.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/continuous.py --quick 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/continuous_vs_hj.py --quick 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/teams.py --quick 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/view_startup.py --repeat 1 specs/example1.py specs/continuous_open.py 2>&1 | tee -a $(BENCH_LOG)
	$(PY) bench/page.py finish $(BENCH_LOG) docs/bench-last.md

clean:
	rm -rf build
