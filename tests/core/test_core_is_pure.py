"""``chance_island_addon.core`` is numpy and the standard library only: no module imports bpy.

Two checks: every import statement of every module (those inside functions too, which an
import-time check would miss) names neither a Blender module nor a part of the add-on outside
``core``; and every module imports in a fresh Python where importing bpy raises.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CORE = os.path.join(ROOT, "chance_island_addon", "core")
PACKAGE = "chance_island_addon.core"

# Modules that exist only inside Blender (or pip's bpy).
BLENDER = {
    "bpy",
    "bpy_extras",
    "bpy_types",
    "mathutils",
    "bmesh",
    "gpu",
    "gpu_extras",
    "bl_math",
    "bl_ui",
    "bl_operators",
    "aud",
    "freestyle",
    "idprop",
    "imbuf",
}


def _core_modules() -> list[tuple[str, str]]:
    """(dotted name, path) of every module under core/."""
    found = []
    for folder, _dirs, files in os.walk(CORE):
        for name in sorted(files):
            if not name.endswith(".py"):
                continue
            path = os.path.join(folder, name)
            rel = os.path.relpath(path, CORE)[:-3].replace(os.sep, ".")
            dotted = PACKAGE if rel == "__init__" else f"{PACKAGE}.{rel}"
            found.append((dotted.removesuffix(".__init__"), path))
    return sorted(found)


def _imports(dotted: str, path: str) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in the file, nested ones included."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    package = dotted if path.endswith("__init__.py") else dotted.rpartition(".")[0]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                name = f"{base}.{node.module}" if node.module else base
            else:
                name = node.module or ""
            names.append((node.lineno, name))
    return names


def test_every_core_module_is_found():
    names = {d for d, _ in _core_modules()}
    assert {PACKAGE, f"{PACKAGE}.node_spec", f"{PACKAGE}.terrain.generate"} <= names
    assert len(names) > 20


def test_no_core_module_imports_bpy_or_the_blender_side_of_the_addon():
    bad = []
    for dotted, path in _core_modules():
        for line, name in _imports(dotted, path):
            root = name.split(".")[0]
            outside = root == "chance_island_addon" and not (
                name == PACKAGE or name.startswith(PACKAGE + ".")
            )
            if root in BLENDER or outside:
                bad.append(f"{os.path.relpath(path, ROOT)}:{line} imports {name}")
    assert not bad, "\n".join(bad)


def test_every_core_module_imports_where_bpy_cannot():
    """A fresh Python whose ``import bpy`` (and mathutils, ...) raises imports them all."""
    modules = [d for d, _ in _core_modules()]
    code = (
        "import sys\n"
        f"for name in {sorted(BLENDER)!r}:\n"
        "    sys.modules[name] = None  # import raises ImportError\n"
        "import importlib\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        f"leaked = sorted(n for n in sys.modules if n.split('.')[0] in {sorted(BLENDER)!r}"
        " and sys.modules[n] is not None)\n"
        "assert not leaked, leaked\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr[-2000:]
