"""The node cache: trees appended from it are the trees the specs build, in every case."""

from __future__ import annotations

import logging
import os

import pytest

bpy = pytest.importorskip("bpy")

import node_cache_worker  # noqa: E402

from chance_island_addon import api, node_cache, nodes  # noqa: E402
from chance_island_addon.core import node_spec as ns  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402

SHIPPED = ns.list_specs(nodes.spec_dir())


@pytest.fixture
def cache(addon, tmp_path, monkeypatch):
    """An empty cache folder of this test, and a count of trees built from specs."""
    root = tmp_path / "cache"
    monkeypatch.setenv(node_cache.ENV, str(root))
    fills = []
    original = nodes._Builder.fill

    def counting_fill(self, tree, spec):
        fills.append(spec["name"])
        return original(self, tree, spec)

    monkeypatch.setattr(nodes._Builder, "fill", counting_fill)
    bpy.ops.wm.read_homefile(use_empty=True)
    return root, fills


def _build(spec):
    target = spec.get("target", "group")
    if target == "group":
        return nodes.build_group(spec)
    owner = nodes.build_material(spec) if target == "material" else nodes.build_world(spec)
    return owner


def _tree(datablock):
    return getattr(datablock, "node_tree", None) or datablock


@pytest.mark.parametrize("path", SHIPPED, ids=os.path.basename)
def test_appended_tree_is_the_built_tree(cache, path):
    root, fills = cache
    spec = ns.load_spec(path)
    built = _build(spec)
    assert fills and fills[-1] == spec["name"]  # nothing cached yet: built
    assert os.path.isfile(node_cache.entry_path(spec))
    exported = nodes.export_tree(_tree(built))

    bpy.ops.wm.read_homefile(use_empty=True)
    fills.clear()
    hits = node_cache.STATS["hits"]
    again = _build(spec)
    assert fills == []  # appended, not built
    assert node_cache.STATS["hits"] > hits
    assert again.name == spec["name"]
    assert nodes.is_current(_tree(again), spec)
    assert nodes.export_tree(_tree(again)) == exported == ns.normalize_spec(spec)


def test_second_island_in_a_new_file_builds_no_tree(cache):
    root, fills = cache
    params = IslandParams.from_values({"terrain": {"size": 32, "erosion_iterations": 0}})
    api.generate_island(bpy.context.scene, params)
    assert fills  # the first island on this machine builds its trees ...
    first = _stamped_trees()

    bpy.ops.wm.read_homefile(use_empty=True)
    fills.clear()
    api.generate_island(bpy.context.scene, params)
    assert fills == []  # ... the next one appends them all
    assert _stamped_trees() == first
    assert list(bpy.data.libraries) == []  # appended, nothing left linked
    # Exactly one of each: no group came along twice.
    names = [g.name for g in bpy.data.node_groups]
    assert not [n for n in names if n[-4:-3] == "." and n[-3:].isdigit()], names


def _stamped_trees() -> dict[str, dict]:
    """Every stamped tree of this file as a spec, by datablock (the workers' own measure)."""
    return node_cache_worker.stamped_trees(bpy, nodes)


def test_group_already_in_the_file_is_shared_not_duplicated(cache):
    spec = nodes.get_spec("CI Terrain")
    nodes.build_material(spec)  # stores the material with its groups
    bpy.ops.wm.read_homefile(use_empty=True)
    deps = ns.dependencies(spec)
    assert deps
    own = {name: nodes.build_group(name) for name in deps}  # the file has them first
    mat = nodes.build_material(spec)
    used = {n.node_tree for n in mat.node_tree.nodes if getattr(n, "node_tree", None)}
    assert set(own.values()) <= used
    assert not any(g.name.endswith(".001") for g in bpy.data.node_groups)


def test_owner_is_replaced_under_its_name_with_its_properties(cache):
    spec = nodes.get_spec("CI Hierarchy Metal")
    nodes.build_material(spec)
    bpy.ops.wm.read_homefile(use_empty=True)
    fresh = bpy.data.materials.new("My Metal")
    fresh["mine"] = 7
    got = nodes.build_material(spec, fresh)
    assert got.name == "My Metal" and got["mine"] == 7
    assert list(bpy.data.materials) == [got]
    assert nodes.is_current(got.node_tree, spec)


def test_used_owner_is_rebuilt_in_place(cache):
    root, fills = cache
    spec = nodes.get_spec("CI Hierarchy Metal")
    nodes.build_material(spec)
    bpy.ops.wm.read_homefile(use_empty=True)
    mat = bpy.data.materials.new("Used")
    me = bpy.data.meshes.new("m")
    me.materials.append(mat)  # a user: the material must stay the same datablock
    fills.clear()
    got = nodes.build_material(spec, mat)
    assert got == mat and fills == [spec["name"]]
    assert me.materials[0] == mat


def test_unreadable_entry_is_rebuilt_with_a_warning(cache, caplog):
    root, fills = cache
    spec = nodes.get_spec("CI Normal Map")
    nodes.build_group(spec)
    path = node_cache.entry_path(spec)
    with open(path, "wb") as fh:
        fh.write(b"not a blend file")
    bpy.ops.wm.read_homefile(use_empty=True)
    fills.clear()
    errors = node_cache.STATS["errors"]
    with caplog.at_level(logging.WARNING, logger=node_cache.__name__):
        tree = nodes.build_group(spec)
    assert fills == [spec["name"]] and nodes.is_current(tree, spec)
    assert node_cache.STATS["errors"] == errors + 1
    assert "could not read" in caplog.text and path in caplog.text


def test_cache_off_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(node_cache.ENV, "off")
    bpy.ops.wm.read_homefile(use_empty=True)
    assert node_cache.cache_root() is None
    tree = nodes.build_group("CI Normal Map")
    assert nodes.is_current(tree, nodes.get_spec("CI Normal Map"))
    assert node_cache.entry_path(nodes.get_spec("CI Normal Map")) is None


def test_other_specs_folders_are_not_cached(cache, tmp_path):
    root, fills = cache
    spec = dict(nodes.get_spec("CI Normal Map"))
    spec.pop("_source")
    folder = tmp_path / "specs"
    folder.mkdir()
    ns.write_spec(spec, str(folder / ns.spec_filename(spec["name"])))
    nodes.build_group(spec["name"], directory=str(folder))
    assert not root.exists() or not any(root.rglob("*.blend"))


def test_new_builder_version_replaces_the_old_folder(cache):
    root, fills = cache
    key = node_cache.cache_key()
    old = root / (key.rsplit("-", 1)[0] + "-000000000000")
    old.mkdir(parents=True)
    (old / "stale.blend").write_bytes(b"x")
    other_blender = root / "4.9.0-abc-000000000000"
    other_blender.mkdir()
    nodes.build_group("CI Normal Map")
    assert (root / key).is_dir()
    assert not old.exists()  # same Blender, older builder: removed
    assert other_blender.exists()  # another Blender's cache is left alone


def test_cached_normal_maps_are_the_computed_ones(cache):
    from chance_island_addon.scene import images

    first = {img.name: list(img.pixels) for img in images.ensure_normal_maps()}
    bpy.ops.wm.read_homefile(use_empty=True)
    hits = node_cache.STATS["hits"]
    again = images.ensure_normal_maps()
    assert node_cache.STATS["hits"] == hits + len(first)
    assert {img.name: list(img.pixels) for img in again} == first
    assert all(img.packed_file is not None for img in again)


def test_an_edited_spec_replaces_its_old_entry(cache):
    spec = dict(nodes.get_spec("CI Normal Map"))
    nodes.build_group(spec)
    old = node_cache.entry_path(spec)
    bpy.ops.wm.read_homefile(use_empty=True)
    edited = dict(spec, version=spec["version"] + 1)
    nodes.build_group(edited)
    new = node_cache.entry_path(edited)
    assert new != old and os.path.isfile(new)
    assert not os.path.exists(old)  # never asked for again: removed


WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "node_cache_worker.py")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _variant_checkout(folder) -> str:
    """A copy of this checkout whose CI Normal Map group has another Strength default.

    It stands for another version of the add-on on the same machine (another branch, a
    spec being edited): the same builder source, so the same cache folder, and the same
    material specs, but one group they use differs.
    """
    import json
    import shutil

    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(
        os.path.join(ROOT, "chance_island_addon"), folder / "chance_island_addon", ignore=ignore
    )
    shutil.copytree(os.path.join(ROOT, "node_groups"), folder / "node_groups")
    path = folder / "node_groups" / "ci_normal_map.json"
    spec = json.loads(path.read_text())
    for item in spec["interface"]:
        if item["name"] == "Strength":
            item["default"] = 3.0
    path.write_text(json.dumps(spec, indent=2))
    return str(folder)


def test_islands_built_at_once_by_several_processes_get_complete_trees(tmp_path):
    """Several processes (two versions of the add-on) fill one empty cache at once."""
    import json
    import subprocess
    import sys

    variant = _variant_checkout(tmp_path / "variant")
    shared = tmp_path / "shared_cache"
    env = {**os.environ, node_cache.ENV: str(shared)}
    # An empty cache (two processes of one version race for each entry, a third of
    # another version writes its own), then the cache the first round filled.
    for round_, checkouts in enumerate(((ROOT, variant, ROOT), (ROOT, variant))):
        procs = []
        for i, checkout in enumerate(checkouts):
            out = tmp_path / f"round{round_}_{i}.json"
            cmd = [sys.executable, WORKER, checkout, str(out)]
            procs.append(
                (
                    checkout,
                    out,
                    subprocess.Popen(
                        cmd,
                        env=env,
                        cwd=str(tmp_path),
                        stdout=subprocess.PIPE,
                        stderr=subprocess.STDOUT,
                        text=True,
                    ),
                )
            )
        for checkout, out, proc in procs:
            log, _ = proc.communicate(timeout=300)
            assert proc.returncode == 0, log
            got = json.loads(out.read_text())
            assert got["cached"].keys() == got["fresh"].keys()
            wrong = [k for k in got["fresh"] if got["cached"][k] != got["fresh"][k]]
            assert not wrong, (round_, checkout, wrong, got["stats"])


@pytest.mark.parametrize("cut", [8, 1000], ids=["end_marker", "body"])
def test_truncated_entry_is_ignored_and_rewritten_whole(cache, cut):
    """A file cut short (a full disk, a killed writer) is never appended, even when
    Blender could still read it (only its end-of-file block missing)."""
    root, fills = cache
    spec = nodes.get_spec("CI Terrain")
    nodes.build_material(spec)
    path = node_cache.entry_path(spec)
    whole = open(path, "rb").read()
    with open(path, "wb") as fh:
        fh.write(whole[:-cut])
    bpy.ops.wm.read_homefile(use_empty=True)
    fills.clear()
    errors = node_cache.STATS["errors"]
    mat = nodes.build_material(spec)
    assert spec["name"] in fills  # built, not appended (its groups may be)
    assert node_cache.STATS["errors"] == errors + 1
    assert nodes.export_tree(mat.node_tree) == ns.normalize_spec(spec)
    assert open(path, "rb").read()[-32:] == whole[-32:]  # written again, whole


def test_foreign_entry_is_ignored_and_rewritten(cache):
    """A whole, readable .blend in an entry's place that is not that entry (another
    spec's tree) is refused by its stamp, and the entry is written again."""
    root, fills = cache
    metal, glow = nodes.get_spec("CI Hierarchy Metal"), nodes.get_spec("CI Hierarchy Glow")
    nodes.build_material(metal)
    nodes.build_material(glow)
    path = node_cache.entry_path(metal)
    with open(node_cache.entry_path(glow), "rb") as src, open(path, "wb") as dst:
        dst.write(src.read())
    bpy.ops.wm.read_homefile(use_empty=True)
    fills.clear()
    errors = node_cache.STATS["errors"]
    mat = nodes.build_material(metal)
    assert fills == [metal["name"]] and node_cache.STATS["errors"] == errors + 1
    assert [m.name for m in bpy.data.materials] == [mat.name]  # nothing foreign left
    assert nodes.export_tree(mat.node_tree) == ns.normalize_spec(metal)
    bpy.ops.wm.read_homefile(use_empty=True)
    fills.clear()
    nodes.build_material(metal)
    assert fills == []  # the rewritten entry is the right one
