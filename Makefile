# Chance Island developer commands. `make render` and `make test` work on a fresh clone
# with Python 3.11 and make: they create .venv (pinned bpy==5.0.1) when it is missing.

PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
BLENDER_EXT = $(shell $(PY) -c "import bpy, os; print(os.path.join(bpy.utils.system_resource('SCRIPTS'), 'addons_core', 'bl_pkg', 'cli', 'blender_ext.py'))")
RENDER_ARGS ?=

.PHONY: venv render test test-core test-blender lint format extension bench clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt
	@command -v $(PYTHON) >/dev/null 2>&1 || { \
	  echo "error: $(PYTHON) not found. bpy 5.0.1 needs Python 3.11 exactly:"; \
	  echo "       install Python 3.11 or run 'make PYTHON=/path/to/python3.11 ...'"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || { \
	  echo "error: $(PYTHON) is Python $$($(PYTHON) -c 'import platform; print(platform.python_version())'), bpy 5.0.1 needs 3.11"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	@touch $(STAMP)

render: $(STAMP)
	@mkdir -p renders
	@start=$$(date +%s); \
	$(PY) scripts/render.py --render-output renders/island.png --overwrite $(RENDER_ARGS) && \
	echo "make render: renders/island.png in $$(( $$(date +%s) - start )) s"

test: lint $(STAMP)
	$(PY) -m pytest -q tests/core
	$(PY) -m pytest -q tests/blender

test-core: $(STAMP)
	$(PY) -m pytest -q tests/core

test-blender: $(STAMP)
	$(PY) -m pytest -q tests/blender

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

extension: $(STAMP)
	@mkdir -p dist
	$(PY) $(BLENDER_EXT) validate .
	$(PY) $(BLENDER_EXT) build --source-dir . --output-dir dist

bench: $(STAMP)
	$(PY) scripts/bench.py

clean:
	rm -rf dist build renders .pytest_cache .ruff_cache
