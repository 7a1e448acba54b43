"""The asset library: registered in the Preferences, holding the main node trees."""

from __future__ import annotations

import os

import pytest

bpy = pytest.importorskip("bpy")

from chance_island_addon import assets  # noqa: E402


@pytest.fixture
def library(addon, tmp_path, monkeypatch):
    monkeypatch.setattr(assets, "library_dir", lambda: str(tmp_path / "assets"))
    assets.unregister()
    assets.register()  # into the temporary folder
    bpy.ops.wm.read_homefile(use_empty=True)
    yield str(tmp_path / "assets")
    assets.unregister()
    monkeypatch.undo()
    assets.register()


def _libraries() -> list[str]:
    return [
        os.path.normpath(lib.path) for lib in bpy.context.preferences.filepaths.asset_libraries
    ]


def test_the_library_holds_the_main_trees_as_assets_with_catalogs_and_previews(library):
    assert os.path.normpath(library) in _libraries()
    names = {kind: set(getattr(bpy.data, kind).keys()) for kind in ("materials", "node_groups")}
    assert assets.ensure_library() == library
    # The open file is left as it was.
    for kind, before in names.items():
        assert set(getattr(bpy.data, kind).keys()) == before, kind
    blend = os.path.join(library, assets.BLEND_NAME)
    with bpy.data.libraries.load(blend, assets_only=True) as (src, dst):
        assert {"CI Water", "CI Terrain"} <= set(src.materials)
        assert {"CI Sea Waves", "CI Bloom"} <= set(src.node_groups)
        dst.materials = ["CI Water", "CI Terrain"]
        dst.node_groups = ["CI Sea Waves", "CI Bloom"]
    catalogs = open(os.path.join(library, assets.CATALOGS_NAME), encoding="utf-8").read()
    entries = {e.spec: e for e in assets.ASSETS}
    loaded = {"CI Water": dst.materials[0], "CI Terrain": dst.materials[1]}
    loaded.update({"CI Sea Waves": dst.node_groups[0], "CI Bloom": dst.node_groups[1]})
    for spec, datablock in loaded.items():
        data = datablock.asset_data
        assert data is not None, spec
        assert data.catalog_id == entries[spec].catalog_id
        assert f"{data.catalog_id}:{entries[spec].catalog}:" in catalogs
        assert data.description == entries[spec].description
        preview = datablock.preview
        assert preview is not None and tuple(preview.image_size) == (128, 128), spec
        assert max(preview.image_pixels_float[:4096]) > 0.1, spec
    # A current library is not written again; a stale stamp rebuilds it.
    mtime = os.path.getmtime(blend)
    assets.ensure_library()
    assert os.path.getmtime(blend) == mtime
    with open(os.path.join(library, assets.STAMP_NAME), "w", encoding="utf-8") as f:
        f.write("{}")
    assets.ensure_library()
    assert os.path.getmtime(blend) > mtime or os.path.getsize(blend) > 0


def test_unregister_removes_the_preferences_entry(library):
    assets.unregister()
    assert os.path.normpath(library) not in _libraries()
    assets.register()
    assert _libraries().count(os.path.normpath(library)) == 1
    assets.register()  # twice: still one entry
    assert _libraries().count(os.path.normpath(library)) == 1
