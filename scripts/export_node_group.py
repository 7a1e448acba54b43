"""Save a node group (or a material's/world's node tree) from a .blend back to its spec.

Usage::

    .venv/bin/python scripts/export_node_group.py FILE.blend GROUP_NAME [-o node_groups/x.json]
    blender -b FILE.blend --python scripts/export_node_group.py -- GROUP_NAME [-o ...]

Without ``-o`` the spec file of the same name in ``node_groups/`` is updated (or
``node_groups/<name in snake case>.json`` created). The version goes up by one when the
content changed; an unchanged group leaves the file alone. ``--stdout`` prints the spec
instead of writing it. Exit codes: 0 done, 2 bad arguments or unknown group, 1 failure.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def _argv() -> list[str]:
    # Inside Blender our arguments follow "--"; as a plain script they are all ours.
    if "--" in sys.argv:
        return sys.argv[sys.argv.index("--") + 1 :]
    return sys.argv[1:]


@contextlib.contextmanager
def _blender_output_to_stderr(active: bool):
    """Send what Blender itself prints on stdout to stderr while ``active``.

    Blender 5.2+ logs lines such as ``color_management | Using OCIO=...`` on the process's
    stdout (file descriptor 1, below Python's ``sys.stdout``); with ``--stdout`` they would
    land in the spec. Yields a text stream on the real stdout.
    """
    if not active:
        yield sys.stdout
        return
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        with os.fdopen(os.dup(saved), "w", encoding="utf-8") as real_stdout:
            yield real_stdout
            real_stdout.flush()
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def main(argv: list[str] | None = None) -> int:
    """Run the exporter; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog="export_node_group.py",
        description="Export a node group from a .blend file to its JSON spec.",
    )
    parser.add_argument(
        "blend",
        metavar="FILE.blend",
        help="the .blend file (omit it when Blender has it open already)",
    )
    parser.add_argument(
        "name", nargs="?", metavar="NAME", help="the node group, material or world to export"
    )
    parser.add_argument("-o", "--output", help="spec file to write (default: see above)")
    parser.add_argument("--no-bump", action="store_true", help="keep the version number")
    parser.add_argument("--stdout", action="store_true", help="print the spec, write nothing")
    args = parser.parse_args(_argv() if argv is None else argv)
    blend, name = (args.blend, args.name) if args.name is not None else (None, args.blend)
    if blend is not None and not os.path.isfile(blend):
        parser.error(f"no such file: {blend}")

    with _blender_output_to_stderr(args.stdout) as out:
        return _export(parser, args, blend, name, out)


def _export(parser, args, blend: str | None, name: str, out) -> int:
    import bpy

    from chance_island_addon import nodes
    from chance_island_addon.core import node_spec

    if blend is not None:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(blend))
    elif not bpy.data.filepath:
        parser.error("no .blend file given and none is open")
    try:
        tree = nodes.find_tree(name)
    except KeyError as exc:
        groups = ", ".join(sorted(g.name for g in bpy.data.node_groups)) or "none"
        print(
            f"export_node_group.py: error: {exc.args[0]} (node groups: {groups})", file=sys.stderr
        )
        return 2
    try:
        if args.stdout:
            out.write(node_spec.dump_spec(nodes.export_tree(tree)))
            return 0
        path = os.path.abspath(args.output or nodes.spec_path(name))
        before = open(path, encoding="utf-8").read() if os.path.exists(path) else None
        nodes.export_group_to_file(tree, path, bump=not args.no_bump)
        changed = before != open(path, encoding="utf-8").read()
        version = node_spec.load_spec(path)["version"]
        state = f"written, version {version}" if changed else f"unchanged, version {version}"
        print(f"{name} -> {path} ({state})")
    except node_spec.NodeSpecError as exc:
        print(f"export_node_group.py: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    code = main()
    if "--" in sys.argv or code:
        # Inside Blender, sys.exit also ends Blender with our code (--python-exit-code
        # is not needed for that).
        sys.exit(code)
