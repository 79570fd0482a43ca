# specshade: `make report` writes the report on built-in defaults, `make test` runs every test.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
REPORT_DIR ?= specshade-report

.PHONY: report test lint tables bench clean node_modules

$(BIN)/specshade: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(BIN)/specshade

report: $(BIN)/specshade
	$(BIN)/specshade report --out $(REPORT_DIR)

test: $(BIN)/specshade node_modules
	$(BIN)/python -m pytest -n 2 -q

# ruff (lint and format) and mypy, as configured in pyproject.toml.
lint: $(BIN)/specshade
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests
	$(BIN)/mypy

# three.js for the browser tests (package.json), into the ignored node_modules/.
node_modules:
	@if [ -f node_modules/three/package.json ]; then :; \
	elif command -v npm >/dev/null 2>&1; then npm install --no-audit --no-fund --no-package-lock; \
	else echo "npm is missing: the three.js browser tests will skip (apt-get install npm)"; fi

tables: $(BIN)/specshade
	$(BIN)/specshade tables

clean:
	rm -rf $(REPORT_DIR) .pytest_cache node_modules
