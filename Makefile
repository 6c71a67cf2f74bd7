# mpsflood developer targets. `make setup-run` is the one command that sets up and runs the main job.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: install test test-long test-all check-wheel bench bench-full lint setup-run run-main regen-reference docs docs-ref clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

# installed once per change of pyproject.toml (the stamp), not again by each target that needs it
install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[dev,docs]"
	touch $@

# the fast tier in one worker process per core (pytest-xdist; TEST_WORKERS=0 runs them in this process)
TEST_WORKERS ?= auto
test: install
	$(BIN)/python -m pytest -q -m "not slow and not long" -n $(TEST_WORKERS) --dist worksteal --durations=15 tests

# the physics checks of half a minute or more (uniform flow, the 3-D still tank, piers, the 3-D ensemble, the
# bench's smoke slice); CI runs them after make test
test-long: install
	$(BIN)/python -m pytest -q -m "long" -n $(TEST_WORKERS) --dist worksteal --durations=10 tests

# the wheel installed into a fresh venv outside the checkout, used from an empty folder (.ci/check_wheel)
check-wheel: install
	.ci/check_wheel $(BIN)/python

test-all: install
	$(BIN)/python -m pytest -q tests

lint: install
	$(BIN)/ruff check mpsflood tests benchmarks

bench: install
	$(BIN)/mpsflood bench

bench-full: install
	$(BIN)/mpsflood bench --full

run-main: install
	$(BIN)/mpsflood run configs/sg07.toml -o out/sg07.nc --overwrite
	$(BIN)/mpsflood plot out/sg07.nc -o out/sg07_plots

setup-run: run-main

# the docs site (docs/, mkdocs.yml) into site/; --strict: a broken link or a page missing from the nav fails
docs: install
	$(BIN)/mkdocs build --strict --site-dir site

# regenerate the config reference page from mpsflood.config.SCHEMA (tests/test_keys.py fails when it is stale)
docs-ref: install
	$(BIN)/mpsflood keys --markdown > docs/reference/config.md

regen-reference: install
	$(BIN)/python -m tests.regen_reference

clean:
	rm -rf out plots site .pytest_cache
