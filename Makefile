# Chance Island developer commands. `make render` and `make test` work on a fresh clone
# with make and Python 3.13: they create .venv (pinned bpy==5.2.4, the current LTS) when it
# is missing. `make test-matrix` runs the whole suite on every supported Blender, each in its
# own environment (.venv-<version>), created here too.

# The default environment: the current LTS.
DEFAULT_BLENDER := 5.2.4
# Every supported Blender (pip's bpy) and the Python its wheel needs.
MATRIX ?= 5.0.1 5.2.4 5.3.1
python_for = $(if $(filter 5.0.%,$(1)),3.11,3.13)

VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
FIND_PYTHON := scripts/find_python.sh
# Set PYTHON=/path/to/python3.13 to skip the search.
ifeq ($(origin PYTHON),undefined)
PYTHON := $(shell $(FIND_PYTHON) $(call python_for,$(DEFAULT_BLENDER)) 2>/dev/null)
endif
# The tests run in JOBS worker processes (pytest-xdist, requirements-tools.txt; JOBS=1 or an
# environment without it: one process). A module whose tests share a module-scoped fixture
# stays on one worker (tests/conftest.py).
JOBS ?= 2
PYTEST = $(PY) -m pytest -q $(shell [ "$(JOBS)" != 1 ] && $(PY) -c "import xdist" 2>/dev/null && echo "-n $(JOBS) --dist loadgroup")
BLENDER_EXT = $(shell $(PY) -c "import bpy, os; print(os.path.join(bpy.utils.system_resource('SCRIPTS'), 'addons_core', 'bl_pkg', 'cli', 'blender_ext.py'))" 2>/dev/null | tail -n 1)
RENDER_ARGS ?=

.PHONY: venv render test test-core test-blender test-matrix test-version lint format extension bench clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt requirements-tools.txt
	@[ -n "$(PYTHON)" ] || { $(FIND_PYTHON) $(call python_for,$(DEFAULT_BLENDER)) >/dev/null; \
	  echo "error: bpy $(DEFAULT_BLENDER) needs Python $(call python_for,$(DEFAULT_BLENDER)): install it or run 'make PYTHON=/path/to/python$(call python_for,$(DEFAULT_BLENDER)) ...'"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit("%d.%d" % sys.version_info[:2] != "$(call python_for,$(DEFAULT_BLENDER))")' || { \
	  echo "error: $(PYTHON) is Python $$($(PYTHON) -c 'import platform; print(platform.python_version())'), bpy $(DEFAULT_BLENDER) needs $(call python_for,$(DEFAULT_BLENDER))"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	@touch $(STAMP)

render: $(STAMP)
	@mkdir -p renders
	@start=$$(date +%s); \
	$(PY) scripts/render.py --render-output renders/island.png --overwrite $(RENDER_ARGS) && \
	echo "make render: renders/island.png in $$(( $$(date +%s) - start )) s"

# One run over both folders: the two workers share the core tests' long modules (the relief
# measures) with the Blender tests, and start Blender once each.
test: lint $(STAMP)
	$(PYTEST) tests/core tests/blender

test-core: $(STAMP)
	$(PYTEST) tests/core

test-blender: $(STAMP)
	$(PYTEST) tests/blender

# The whole suite on every version in MATRIX (e.g. `make test-matrix MATRIX="5.0.1 5.3.1"`);
# the versions in ALONE run each test module alone, its tests in reverse order.
# A version whose Python is missing is reported in one line and skipped (STRICT=1: failed);
# the others still run. Fails when any version fails.
test-matrix: $(STAMP)
	@PYTHON_DEFAULT="$(PYTHON)" DEFAULT_BLENDER="$(DEFAULT_BLENDER)" STRICT="$(STRICT)" JOBS="$(JOBS)" \
	  ALONE="$(ALONE)" scripts/test_matrix.sh $(MATRIX)

# The whole suite on one version: `make test-version V=5.3.1`.
test-version:
	@[ -n "$(V)" ] || { echo "usage: make test-version V=5.3.1"; exit 2; }
	@PYTHON_DEFAULT="$(PYTHON)" DEFAULT_BLENDER="$(DEFAULT_BLENDER)" STRICT=1 JOBS="$(JOBS)" \
	  scripts/test_matrix.sh $(V)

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
