"""Fixtures and hooks of the whole suite (tests/core and tests/blender)."""

from __future__ import annotations

import pytest


def pytest_addoption(parser):
    parser.addoption(
        "--reverse-order",
        action="store_true",
        help="run the tests in reverse order (modules last to first, each module's tests "
        "last to first): a test that passes only after another one fails here "
        "(scripts/test_matrix.sh runs one version's modules this way, each alone)",
    )


def pytest_configure(config):
    # Registered here too, so the mark is known without pytest-xdist (a serial run).
    config.addinivalue_line("markers", "xdist_group(name): run these tests in one worker")


def pytest_collection_modifyitems(config, items):
    """Keep the tests of a module that shares a module-scoped fixture on one worker.

    With ``pytest -n 2 --dist loadgroup`` (the Makefile's) the other tests are spread one
    by one; a module whose tests read one island built by a module fixture (a render, a
    scatter) would otherwise build it once on each worker.
    """
    if config.getoption("--reverse-order"):
        items.reverse()
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        defs = info.name2fixturedefs.values() if info is not None else ()
        if any(d and d[-1].scope == "module" for d in defs):
            item.add_marker(pytest.mark.xdist_group(name=item.module.__name__))
