# reachavoid: make synth SPEC=example1 | make test
SPEC ?= example1
PY := .venv/bin/python
RA := $(PY) -m reachavoid.cli
STAMP := .venv/.installed
BENCH_STAMP := .venv/.bench-installed

.PHONY: setup synth matrix games simulate notebooks docs test lint pytest bench bench-quick bench-teams clean

$(STAMP): pyproject.toml scripts/setup.sh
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

# a parameter study on a local Dask cluster (resumable: run it again to finish an interrupted one)
.PHONY: sweep-example
sweep-example: $(STAMP)
	$(RA) sweep specs/sweeps/speed_ratio.py --out build/sweeps/speed_ratio
	$(RA) sweep specs/sweeps/continuous_speed_ratio.py --out build/sweeps/continuous_speed_ratio

notebooks: $(STAMP)
	$(PY) -m reachavoid.notebooks notebooks build/notebooks

docs: $(STAMP)
	$(PY) scripts/build_docs.py build/docs

lint: $(STAMP)
	$(PY) -m ruff check reachavoid tests specs bench
	$(PY) -m mypy

pytest: $(STAMP)
	$(PY) -m pytest -q -n 2

test: lint pytest

# The [bench] extra (hj_reachability with jax, the continuous game's numerical baseline)
# is installed only for the benchmarks, so that setup stays fast.
$(BENCH_STAMP): $(STAMP)
	$(PY) -m pip install -q 'hj-reachability==0.7.0' 'jax==0.10.2'
	touch $(BENCH_STAMP)

bench: $(BENCH_STAMP)
	$(PY) bench/run.py
	$(PY) bench/controller.py specs/example1.py specs/hexagon.py
	$(PY) bench/continuous.py
	$(PY) bench/continuous_vs_hj.py
	$(PY) bench/teams.py
	$(PY) bench/memory.py

bench-teams: $(STAMP)
	$(PY) bench/teams.py --long

bench-quick: $(BENCH_STAMP)
	$(PY) bench/run.py --quick
	$(PY) bench/controller.py specs/example1.py
	$(PY) bench/continuous.py --quick
	$(PY) bench/continuous_vs_hj.py --quick
	$(PY) bench/teams.py --quick

clean:
	rm -rf build
