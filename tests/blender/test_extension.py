"""The built extension as a user gets it: Blender's own validator, builder and installer."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import zipfile

import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def blender_ext() -> str:
    return os.path.join(
        bpy.utils.system_resource("SCRIPTS"), "addons_core", "bl_pkg", "cli", "blender_ext.py"
    )


def test_manifest_validates():
    proc = subprocess.run(
        [sys.executable, blender_ext(), "validate", ROOT], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_built_zip_installs_and_its_operator_works(tmp_path):
    dist = tmp_path / "dist"
    dist.mkdir()
    proc = subprocess.run(
        [sys.executable, blender_ext(), "build", "--source-dir", ROOT, "--output-dir", str(dist)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (zip_path,) = dist.glob("*.zip")
    names = zipfile.ZipFile(zip_path).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "chance_island_addon/core/terrain/generate.py" in names
    assert not any(n.startswith(("tests/", "scripts/", ".venv", ".git/")) for n in names)
    # One zip for every supported Blender: built by this version's own builder, it still
    # says 5.0.0 is the oldest it runs on.
    manifest = zipfile.ZipFile(zip_path).read("blender_manifest.toml").decode()
    assert 'blender_version_min = "5.0.0"' in manifest

    # A fresh process: the installed copy must work on its own, not the source tree.
    script = textwrap.dedent(
        f"""
        import sys, bpy
        sys.path = [p for p in sys.path if p not in ("", {ROOT!r})]
        repo = bpy.context.preferences.extensions.repos.new(
            name="CI Test", module="ci_test", custom_directory={str(tmp_path / "repo")!r},
            source="USER")
        res = bpy.ops.extensions.package_install_files(
            filepath={str(zip_path)!r}, repo="ci_test", enable_on_install=True)
        assert res == {{"FINISHED"}}, res
        mod = sys.modules["bl_ext.ci_test.chance_island_addon"]
        assert mod.__file__.startswith({str(tmp_path / "repo")!r}), mod.__file__
        bpy.ops.wm.read_homefile(use_empty=True)
        assert bpy.ops.chance_island.generate(size=24, seed=3) == {{"FINISHED"}}
        ob = next(o for o in bpy.context.scene.objects if o.get("ci_role") == "terrain")
        print("VERTS", len(ob.data.vertices))
        # Installed, its node cache defaults to the extension's own user folder.
        cache = sys.modules["bl_ext.ci_test.chance_island_addon.chance_island_addon.node_cache"]
        own = bpy.utils.extension_path_user("bl_ext.ci_test.chance_island_addon")
        root = cache.user_folder("node_cache")
        print("CACHE", root.startswith(own), root)
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=str(tmp_path),
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "VERTS 576" in proc.stdout
    assert "CACHE True" in proc.stdout, proc.stdout[-2000:]
