# specshade: `make report` writes the report on built-in defaults, `make test` runs every test.
#
# The development environment is locked: requirements/dev.lock holds the exact version and
# hashes of every Python package that the tests, the lint and the browser tests use (made by
# uv from the ranges in pyproject.toml), package-lock.json those of three.js. `make lock`
# refreshes both; `make test-latest` tries the newest releases inside the ranges instead.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
LOCK := requirements/dev.lock
LATEST := .venv-latest
REPORT_DIR ?= specshade-report
# The whole suite on two workers; `make test-fast` leaves out the tests marked slow (the wheel
# install, the C and shader compilers, wgpu and Chromium).
PYTEST := -m pytest -n 2 -q
# Line and branch coverage of src/specshade; the floor (fail_under) is in pyproject.toml.
COVERAGE := --cov=specshade --cov-branch --cov-report=term:skip-covered --cov-report=xml

.PHONY: report test test-fast test-latest coverage lint lock mutation tables bench clean node_modules

$(BIN)/specshade: pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $@

report: $(BIN)/specshade
	$(BIN)/specshade report --out $(REPORT_DIR)

# Under CI (the variable set), with coverage and its floor.
test: $(BIN)/specshade node_modules
	$(BIN)/python $(PYTEST) $(if $(CI),$(COVERAGE))

test-fast: $(BIN)/specshade
	$(BIN)/python $(PYTEST) -m "not slow"

# The whole suite under coverage.py, as CI runs it: fails below the floor.
coverage: $(BIN)/specshade node_modules
	$(BIN)/python $(PYTEST) $(COVERAGE)

# ruff (lint and format) and mypy, as configured in pyproject.toml.
lint: $(BIN)/specshade
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests
	$(BIN)/mypy

# Mutation testing of forms/ by mutmut, as configured in pyproject.toml ([tool.mutmut]); its
# working copy is mutants/. Not part of CI: 7 minutes on two cores.
mutation: $(BIN)/specshade
	NUMBA_DISABLE_JIT=1 SPECSHADE_CACHE_DIR= $(BIN)/mutmut run --max-children 2
	$(BIN)/mutmut results

# Early warning, not a gate: the newest releases inside pyproject.toml's ranges, in a venv of
# their own, through the lint and the whole suite. What it installed is printed first.
test-latest: node_modules
	rm -rf $(LATEST)
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet --upgrade pip
	$(LATEST)/bin/python -m pip install --quiet --upgrade --upgrade-strategy eager -e '.[test]'
	$(LATEST)/bin/python -m pip list --format=freeze
	$(LATEST)/bin/ruff check src tests
	$(LATEST)/bin/ruff format --check src tests
	$(LATEST)/bin/mypy
	SPECSHADE_UNLOCKED=1 $(LATEST)/bin/python $(PYTEST)

# Refresh the lock: the newest releases inside the ranges, for every platform and Python
# from 3.11 on, with hashes; and three.js's entry in package-lock.json.
lock: $(BIN)/specshade
	$(BIN)/uv pip compile pyproject.toml --extra test --universal --python-version 3.11 \
		--generate-hashes --upgrade --quiet --output-file $(LOCK)
	npm install --package-lock-only --no-audit --no-fund

# three.js for the browser tests, exactly as package-lock.json holds it, into node_modules/.
node_modules:
	@if [ -f node_modules/three/package.json ]; then :; \
	elif command -v npm >/dev/null 2>&1; then npm ci --no-audit --no-fund; \
	else echo "npm is missing: the three.js browser tests will skip (apt-get install npm)"; fi

tables: $(BIN)/specshade
	$(BIN)/specshade tables

clean:
	rm -rf $(REPORT_DIR) .pytest_cache node_modules $(LATEST) coverage.xml .coverage mutants
