"""A per-machine cache of the node trees built from the specs, appended instead of rebuilt.

(And of the add-on's fixed packed images, the tileable normal maps, the same way.)

Building a tree from its spec through the Python API is slow: Blender updates the whole
tree for every link and value set from Python, so the nineteen trees of a fresh island
took about 0.7 s of a 1024² generation. Appending the same tree from a small .blend takes
a few milliseconds. So the first time a spec is built on a machine, the fresh tree is
written to ``<cache>/<key>/<spec file name>-<spec hash>.blend``, and later builds in other
files append it from there.

What makes a cached tree the right one:

- the file name carries the content hash of the spec *and of every group it uses*
  (transitively): a material cached by another version of the add-on whose groups differ
  (another branch, a spec being edited) is another entry, never this one. The appended
  tree carries the same stamps as a built one (:func:`.nodes.is_current` checks them
  again after appending);
- ``<key>`` names the Blender build and hashes the builder's own source (``nodes.py``,
  ``core/node_spec.py``, this module, and the normal-map code): another Blender or another
  interpretation of the specs gets another folder (older folders of the same Blender are
  removed), and an edited spec's new entry replaces its old one;
- only trees that nothing uses yet go in or come out: a group that is not in the file,
  a material or world with no users. A tree that exists, or is used, is handled as
  before (reused while current, else rebuilt in place), so modifiers, drivers and links
  to it survive;
- groups the cached tree uses come along; where the file already has a group of that
  spec, users are moved to the file's own and the copy is removed.

What makes it safe with several processes at once (several Blenders, test workers):

- an entry is written to a temporary file in its own folder and moved into place with
  ``os.replace``: a reader sees the whole file or none;
- a file is appended only when it starts as a .blend and ends with its end-of-file
  block, and the appended datablock must carry the entry's own name
  (``ci_cache_entry``, set only for the write) and the node and link counts it was
  written with; otherwise it is removed again, the tree is built and the entry
  rewritten. So a truncated, half-read or foreign file is never used;
- readers and writers hold a shared lock on ``<key>/.lock``; removing files (older
  entries, other builder versions' folders) takes it exclusively, without waiting, and is
  skipped while anyone reads or writes.

``CHANCE_ISLAND_NODE_CACHE`` sets the folder; ``off`` (or ``0``) turns the cache off.
The default folder is the extension's user folder when installed as an extension, else
``$XDG_CACHE_HOME/chance_island/node_cache`` (``~/.cache/chance_island/node_cache``). A
cache that cannot be read or written is skipped with a warning: the tree is built instead.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import uuid
from collections import Counter
from collections.abc import Mapping
from typing import Any

import bpy

from .core import node_spec as ns

try:  # POSIX; elsewhere the atomic writes and the checks on read still hold
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

ENV = "CHANCE_ISLAND_NODE_CACHE"
STATS: Counter = Counter()
"""``hits`` (appended), ``stores`` (written) and ``errors`` since the add-on loaded."""

_log = logging.getLogger(__name__)
_HERE = os.path.dirname(os.path.abspath(__file__))
_BUILDER_SOURCES = (
    "nodes.py",
    os.path.join("core", "node_spec.py"),
    "node_cache.py",
    os.path.join("core", "normalmap.py"),
    os.path.join("scene", "images.py"),
)
_KEY: str | None = None
ENTRY_PROP = "ci_cache_entry"
"""Custom property naming the entry a cached datablock was written as (only in the file)."""
SHAPE_PROP = "ci_cache_shape"
"""Custom property with the node and link counts the cached tree was written with."""
_LOCK_NAME = ".lock"
_BAD: set[str] = set()
"""Entries found unusable in this process: the next store rewrites them."""


def user_folder(name: str, create: bool = False) -> str:
    """The add-on's own folder ``name``: in the extension's user folder when installed as
    an extension, else under ``$XDG_CACHE_HOME/chance_island`` (``~/.cache``).

    Parameters
    ----------
    name:
        The sub-folder (``node_cache``, ``assets``).
    create:
        Make the extension's folder when missing (the cache folder is made by its users).
    """
    package = __package__ or ""
    if package.startswith("bl_ext."):
        # bl_ext.<repository>.<extension>: the extension's module, whatever sits below it.
        extension = ".".join(package.split(".")[:3])
        try:
            return bpy.utils.extension_path_user(extension, path=name, create=create)
        except (ValueError, RuntimeError):
            pass
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "chance_island", name)


def cache_root() -> str | None:
    """The cache folder, or None when ``CHANCE_ISLAND_NODE_CACHE`` turns the cache off.

    Returns
    -------
    str or None
        The folder that holds one sub-folder per Blender build and builder version.
    """
    value = os.environ.get(ENV, "").strip()
    if value.lower() in ("off", "0", "false", "no"):
        return None
    return os.path.abspath(value) if value else user_folder("node_cache")


def cache_key() -> str:
    """Sub-folder name: the Blender version and build, and a hash of the builder's source.

    Returns
    -------
    str
        e.g. ``"5.2.4-1a2b3c4d5e6f-0123456789ab"``.
    """
    global _KEY
    if _KEY is None:
        digest = hashlib.sha256()
        for rel in _BUILDER_SOURCES:
            with open(os.path.join(_HERE, rel), "rb") as fh:
                digest.update(fh.read())
        version = ".".join(str(v) for v in bpy.app.version)
        build = bpy.app.build_hash.decode() if isinstance(bpy.app.build_hash, bytes) else ""
        _KEY = f"{version}-{build[:12] or 'local'}-{digest.hexdigest()[:12]}"
    return _KEY


def entry_path(spec: Mapping[str, Any]) -> str | None:
    """Where the cached tree of ``spec`` lives (existing or not); None when off.

    Parameters
    ----------
    spec:
        A validated spec.
    """
    root = cache_root()
    if root is None:
        return None
    stem = ns.spec_filename(spec["name"])[: -len(".json")]
    return os.path.join(root, cache_key(), f"{stem}-{deep_hash(spec)}.blend")


def deep_hash(spec: Mapping[str, Any]) -> str:
    """Content hash of ``spec`` and of the shipped specs of every group it uses.

    A cached material or group holds the groups it uses as they were when it was
    written: its entry is only the right one while those groups are the same too.

    Parameters
    ----------
    spec:
        A validated spec.

    Returns
    -------
    str
        16 hex digits.
    """
    from .nodes import spec_dir

    digest = hashlib.sha256(ns.spec_hash(spec).encode())
    todo = list(ns.dependencies(spec))
    if not todo:  # most specs: no need to look at the folder (its files are stat'ed)
        return digest.hexdigest()[:16]
    shipped = ns.load_specs(spec_dir())
    seen = {spec["name"]}
    while todo:
        name = todo.pop(0)
        if name in seen:
            continue
        seen.add(name)
        dep = shipped.get(name)
        digest.update(f"|{name}:{ns.spec_hash(dep) if dep is not None else '-'}".encode())
        if dep is not None:
            todo.extend(ns.dependencies(dep))
    return digest.hexdigest()[:16]


def _entry_name(path: str) -> str:
    """What a cached datablock of ``path`` must carry in :data:`ENTRY_PROP`."""
    return f"{cache_key()}/{os.path.basename(path)}"


@contextlib.contextmanager
def _locked(folder: str, exclusive: bool = False):
    """Hold ``folder``'s lock: shared (wait) or exclusive (no wait: yields False if busy)."""
    if fcntl is None:
        yield True
        return
    try:
        fd = os.open(os.path.join(folder, _LOCK_NAME), os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        yield not exclusive  # no lock file (read-only cache): reading is still safe
        return
    try:
        if exclusive:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                yield False
                return
        else:
            fcntl.flock(fd, fcntl.LOCK_SH)
        yield True
    finally:
        os.close(fd)  # releases the lock


def _looks_whole(path: str) -> bool:
    """Whether ``path`` starts as a .blend and ends with its end-of-file (ENDB) block."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(12)
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            if size < 64:
                return False
            # The ENDB block's header is the last thing written: 32 bytes in the file
            # format of Blender 5 ("BLENDER17"), 24 or 20 (8- or 4-byte pointers) before.
            if head.startswith(b"BLENDER17"):
                last = 32
            elif head[7:8] in (b"-", b"_"):
                last = 24 if head[7:8] == b"-" else 20
            else:
                return False
            fh.seek(size - last)
            return fh.read(4) == b"ENDB"
    except OSError:
        return False


def _shape(datablock) -> list[int]:
    tree = getattr(datablock, "node_tree", None)
    if tree is None and isinstance(datablock, bpy.types.NodeTree):
        tree = datablock
    if tree is None:
        return [0, 0]
    return [len(tree.nodes), len(tree.links)]


def image_entry_path(stamp: str) -> str | None:
    """Where the cached image made from ``stamp`` (its parameters) lives; None when off.

    Parameters
    ----------
    stamp:
        The text that fixes the image's pixels (see :mod:`.scene.images`).
    """
    root = cache_root()
    if root is None:
        return None
    digest = hashlib.sha256(stamp.encode()).hexdigest()[:16]
    # "_image": spec file names never start with "_", so store() never prunes these.
    return os.path.join(root, cache_key(), f"_image-{digest}.blend")


def load_image(stamp: str, name: str) -> bpy.types.Image | None:
    """Append the cached packed image of ``stamp`` as ``name`` (which must be free).

    Parameters
    ----------
    stamp:
        The text that fixes the image's pixels.
    name:
        Its name in this file; nothing may hold it yet.

    Returns
    -------
    bpy.types.Image or None
        The appended image; None when not cached (or off).
    """
    path = image_entry_path(stamp)
    if path is None or not os.path.isfile(path) or name in bpy.data.images:
        return None
    image = _load(path, "images", None)
    if image is None:
        return None
    image.name = name
    STATS["hits"] += 1
    return image


def store_image(image: bpy.types.Image, stamp: str) -> None:
    """Write a packed image just made from ``stamp`` to the cache (see :func:`store`)."""
    _write(image, image_entry_path(stamp))


_APPENDED = ("node_groups", "materials", "worlds", "images", "textures")
"""What an append of a cached entry can bring along (removed again when it is refused)."""


def _load(path: str, collection: str, name: str | None):
    """Append from a checked entry under its folder's lock; None (warned) when refused.

    Everything the append brought is removed again when the file is not whole, Blender
    cannot read it, or the datablock is not the entry's own (:data:`ENTRY_PROP`,
    :data:`SHAPE_PROP`); the entry is then rewritten by the next :func:`store`.
    """
    before = {c: {d.as_pointer() for d in getattr(bpy.data, c)} for c in _APPENDED}
    folder = os.path.dirname(path)
    try:
        with _locked(folder):
            if not _looks_whole(path):
                raise OSError("not a whole .blend file (cut short?)")
            loaded = _append(path, collection, name, before["node_groups"])
        if loaded.get(ENTRY_PROP) != _entry_name(path):
            raise OSError(f"it holds {loaded.get(ENTRY_PROP)!r}, not this entry")
        if list(loaded.get(SHAPE_PROP, [])) != _shape(loaded):
            raise OSError(f"its tree is incomplete ({_shape(loaded)} nodes/links)")
    except (OSError, RuntimeError, ValueError, TypeError, AttributeError) as exc:
        _remove_new(before)
        _forget_library(path)
        _BAD.add(path)
        _warn("read", path, exc)
        return None
    for key in (ENTRY_PROP, SHAPE_PROP):
        if key in loaded:
            del loaded[key]
    return loaded


def _remove_new(before: Mapping[str, set[int]]) -> None:
    """Remove the datablocks that are not in ``before`` (what a refused append brought)."""
    for collection, pointers in before.items():
        coll = getattr(bpy.data, collection)
        for datablock in [d for d in coll if d.as_pointer() not in pointers]:
            with contextlib.suppress(ReferenceError, RuntimeError):
                coll.remove(datablock)


def _append(path: str, collection: str, name: str | None, before: set[int]):
    """Append one ID of ``collection`` (by name; None: the file's only one) from ``path``."""
    with bpy.data.libraries.load(path, link=False) as (src, dst):
        names = list(getattr(src, collection))
        wanted = [name] if name is not None else names[:1]
        if not wanted or wanted[0] not in names:
            raise OSError(f"{path} holds no {collection} {wanted[0] if wanted else ''!r}")
        setattr(dst, collection, wanted)
    _forget_library(path)
    loaded = getattr(dst, collection)[0]
    if not isinstance(loaded, bpy.types.ID):
        raise OSError(f"{path}: Blender could not append {wanted[0]!r}")
    _merge_groups(before, keep=loaded if collection == "node_groups" else None)
    return loaded


def _forget_library(path: str) -> None:
    """Remove the library entry an append leaves behind (nothing is linked from it)."""
    for lib in list(bpy.data.libraries):
        if os.path.normpath(bpy.path.abspath(lib.filepath)) == os.path.normpath(path):
            bpy.data.libraries.remove(lib)


def _merge_groups(before: set[int], keep) -> None:
    """Point users of appended copies of groups the file already had at the file's own."""
    for group in [g for g in bpy.data.node_groups if g.as_pointer() not in before]:
        if keep is not None and group == keep:
            continue
        spec_name = group.get("ci_spec_name")
        own = bpy.data.node_groups.get(spec_name) if spec_name else None
        if own is not None and own != group and own.as_pointer() in before:
            group.user_remap(own)
            bpy.data.node_groups.remove(group)


def _warn(action: str, path: str, exc: Exception) -> None:
    STATS["errors"] += 1
    _log.warning("node cache: could not %s %s (%s); building instead", action, path, exc)


def load_group(spec: Mapping[str, Any]) -> bpy.types.NodeTree | None:
    """Append the cached group of ``spec`` into a file that has no group of its name.

    Parameters
    ----------
    spec:
        A validated group spec.

    Returns
    -------
    bpy.types.NodeTree or None
        The appended group, named like the spec; None when not cached (or off).
    """
    path = entry_path(spec)
    if path is None or not os.path.isfile(path) or spec["name"] in bpy.data.node_groups:
        return None
    group = _load(path, "node_groups", spec["name"])
    if group is None:
        return None
    if group.name != spec["name"]:  # cannot happen for a missing name; never keep a twin
        bpy.data.node_groups.remove(group)
        return None
    STATS["hits"] += 1
    return group


def load_owner(kind: str, spec: Mapping[str, Any], owner: bpy.types.ID) -> bpy.types.ID | None:
    """Replace an unused material or world by the cached one of ``spec``.

    Parameters
    ----------
    kind:
        ``"material"`` or ``"world"``.
    spec:
        A validated spec of that target.
    owner:
        The material or world to fill; it must have no users (a fresh one). It is
        removed, and the appended one takes its name and custom properties.

    Returns
    -------
    bpy.types.Material or bpy.types.World or None
        The appended owner; None when not cached (or off), and ``owner`` is untouched.
    """
    path = entry_path(spec)
    if path is None or owner.users != 0 or owner.library is not None or not os.path.isfile(path):
        return None
    collection = "materials" if kind == "material" else "worlds"
    loaded = _load(path, collection, None)
    if loaded is None:
        return None
    name = owner.name
    props = {k: owner[k] for k in owner.keys()}
    owner.user_remap(loaded)
    getattr(bpy.data, collection).remove(owner)
    loaded.name = name
    for k, v in props.items():
        loaded[k] = v
    STATS["hits"] += 1
    return loaded


def store(datablock: bpy.types.ID, spec: Mapping[str, Any]) -> None:
    """Write a tree just built from ``spec`` (a group, or its material or world) to the cache.

    Parameters
    ----------
    datablock:
        A node group created by this build, or a material or world that had no users
        when its tree was filled (the caller decides: nothing else may be stored).
    spec:
        The spec it was built from.
    """
    path = entry_path(spec)
    if _write(datablock, path):
        # Older versions of this spec (other content hashes) will not be asked for again
        # by this version; removed only while nobody reads or writes the folder.
        folder, name = os.path.split(path)
        stem = name.rsplit("-", 1)[0]
        with _locked(folder, exclusive=True) as alone:
            for other in os.listdir(folder) if alone else ():
                if other != name and other.endswith(".blend") and other.rsplit("-", 1)[0] == stem:
                    with contextlib.suppress(OSError):
                        os.remove(os.path.join(folder, other))


def _write(datablock, path: str | None) -> bool:
    """Write ``datablock`` (and what it uses) to ``path``; True if written.

    An entry that exists is kept unless this process found it unusable. The file is
    written whole under a temporary name in the same folder, checked, and moved into
    place in one step (``os.replace``), so a reader sees the old file, the new one or
    none, never a part.
    """
    if path is None or (os.path.isfile(path) and path not in _BAD):
        return False
    folder = os.path.dirname(path)
    tmp = os.path.join(
        folder, f".{os.path.basename(path)}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp"
    )
    # Stamped only for the write: the entry's name and the tree's size, checked on read.
    datablock[ENTRY_PROP] = _entry_name(path)
    datablock[SHAPE_PROP] = _shape(datablock)
    try:
        if not os.path.isdir(folder):
            os.makedirs(folder, exist_ok=True)
            _prune_siblings(folder)
        with _locked(folder):
            bpy.data.libraries.write(tmp, {datablock}, compress=False)
            if not _looks_whole(tmp):
                raise OSError("the written file is not whole")
            os.replace(tmp, path)  # atomic: a reader never sees half a file
    except (OSError, RuntimeError) as exc:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        _warn("write", path, exc)
        return False
    finally:
        for key in (ENTRY_PROP, SHAPE_PROP):
            if key in datablock:
                del datablock[key]
    _BAD.discard(path)
    STATS["stores"] += 1
    return True


def _prune_siblings(folder: str) -> None:
    """Remove cache folders of the same Blender build made by other builder versions.

    A folder another process is using (its lock held) is left for later.
    """
    parent, own = os.path.split(folder)
    prefix = own.rsplit("-", 1)[0] + "-"
    for other in os.listdir(parent):
        path = os.path.join(parent, other)
        if other != own and other.startswith(prefix) and os.path.isdir(path):
            with _locked(path, exclusive=True) as alone:
                if alone:
                    shutil.rmtree(path, ignore_errors=True)
