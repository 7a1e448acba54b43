"""Every CLI flag and operator property fed bad values: clear message, clean exit, no files.

The tables are generated from ``scripts/render.py``'s parser and the operator's RNA
properties when the test runs, so flags and properties added later are covered too.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os

import pytest

bpy = pytest.importorskip("bpy")

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core.island import PARTS  # noqa: E402
from chance_island_addon.core.params import field_specs  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load_cli():
    spec = importlib.util.spec_from_file_location(
        "ci_render_cli", os.path.join(ROOT, "scripts", "render.py")
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CLI = load_cli()
GENERIC_BAD = ("", "-1", "nan", "abc", "1e99", "99999999999")


def _param_specs() -> dict[str, object]:
    return {
        CLI._dest(part, f.name): spec
        for part, cls in PARTS.items()
        for f, spec in field_specs(cls)
    }


def _number_cases(spec, is_int: bool) -> list[str]:
    cases = ["nan", "inf", "-inf", "abc", ""]
    if spec.minimum is not None:
        cases.append(str(int(spec.minimum) - 1 if is_int else spec.minimum - 1.0))
        if spec.minimum > 0:
            cases.append("0")
    if spec.maximum is not None:
        cases.append(str(int(spec.maximum) * 10 + 1 if is_int else spec.maximum * 10 + 1))
    if is_int:
        cases.append("1.5")
    return cases


def cli_cases() -> list[tuple[str, list[str]]]:
    """(flag, argv) for every bad value of every flag of the parser."""
    parser = CLI.build_parser()
    specs = _param_specs()
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction) or not action.option_strings:
            continue
        flag = action.option_strings[0]
        if action.nargs == 0 or isinstance(action, argparse.BooleanOptionalAction):
            out.append((flag, [f"{flag}=abc"]))
            continue
        if action.dest in specs:
            spec = specs[action.dest]
            if spec.subtype == "FILE_PATH":  # a file to read: empty is "none"
                values = ["{tmp}", "{tmp}/missing.png", "{tmp}/a_file"]
            elif action.type in (int, float):
                values = _number_cases(spec, action.type is int)
            else:
                values = ["", "no-such-choice"]
        elif action.metavar == "PATH":
            values = ["", "{tmp}", "{tmp}/a_file/x.png", "{tmp}/a_file"]
            if flag.startswith("--export"):
                values.append("{tmp}/wrong.extension")
        elif action.choices:
            values = ["", "no-such-choice"]
        else:
            values = list(GENERIC_BAD)
        out.extend((flag, [flag, v]) for v in values)
    return out


CASES = cli_cases()


@pytest.mark.parametrize(("flag", "argv"), CASES, ids=[" ".join(a) for _, a in CASES])
def test_cli_flag_bad_value(flag, argv, tmp_path, monkeypatch, capsys):
    (tmp_path / "a_file").write_text("not a folder")
    monkeypatch.chdir(tmp_path)

    def must_not_build(*args, **kwargs):
        raise AssertionError(f"{argv} was accepted and the build started")

    monkeypatch.setattr(CLI, "_run", must_not_build)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    before = sorted(os.listdir(tmp_path))
    try:
        code = CLI.main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    # The message names the flag or the parameter behind it.
    names = {flag, flag.lstrip("-"), flag.lstrip("-").replace("-", "_")}
    assert any(n in lines[0] for n in names), lines[0]
    assert sorted(os.listdir(tmp_path)) == before  # no partial output


def test_table_covers_every_flag():
    flags = {f for f, _ in CASES}
    parser = CLI.build_parser()
    expected = {a.option_strings[0] for a in parser._actions if a.option_strings} - {"-h"}
    assert flags == expected


def operator_cases() -> list[tuple[str, object]]:
    """(property, bad value) for every property the Generate operator declares.

    Read from the operator class's property definitions (what Blender registers as its
    RNA properties), so the table is known at collection time, before registration.
    """
    from chance_island_addon.ui.operators import CHANCE_ISLAND_OT_generate

    out = []
    for name, prop in CHANCE_ISLAND_OT_generate.__annotations__.items():
        kind = prop.function.__name__
        kw = prop.keywords
        if kind in {"IntProperty", "FloatProperty"}:
            lo, hi = kw.get("min", -(2**31)), kw.get("max", 2**31 - 1)
            values = [lo - 1, 0, -1, hi * 10, float("nan"), float("inf"), "abc", None, [1, 2]]
        elif kind == "EnumProperty":
            values = ["", "NO_SUCH_ITEM", 3]
        elif kind == "BoolProperty":
            values = ["abc", None]
        else:
            values = [None, 3]
        out.extend((name, v) for v in values)
    return out


OP_CASES = operator_cases()


@pytest.mark.parametrize(("name", "value"), OP_CASES, ids=[f"{n}={v!r}" for n, v in OP_CASES])
def test_operator_property_bad_value(clean_scene, monkeypatch, name, value):
    calls = []

    class Report:
        def summary(self):
            return "stub"

    def record(scene, params, progress=None):
        calls.append(params)
        return Report()

    monkeypatch.setattr(api, "generate_island", record)
    settings_before = {
        part: {f.name: getattr(getattr(clean_scene.chance_island, part), f.name)
               for f, _ in field_specs(cls)}
        for part, cls in PARTS.items()
    }  # fmt: skip
    try:
        result = bpy.ops.chance_island.generate(**{name: value})
    except (TypeError, ValueError) as err:
        # Refused by Blender's property system, in its own words: it names the operator's
        # property, except for enums, where it lists that property's own choices (or says a
        # non-string is no enum), which identifies the field as well.
        from chance_island_addon.ui.operators import CHANCE_ISLAND_OT_generate

        prop = CHANCE_ISLAND_OT_generate.__annotations__[name]
        if prop.function.__name__ == "EnumProperty":
            items = tuple(item[0] for item in prop.keywords["items"])
            assert str(items) in str(err) or "expected a string enum" in str(err), str(err)
        else:
            assert f"CHANCE_ISLAND_OT_generate.{name} " in str(err), str(err)
        result = None
    except RuntimeError as err:
        # Refused by our validation: an error report naming the parameter.
        from chance_island_addon.ui.operators import OPERATOR_FIELDS

        field = next((f for _, f, op in OPERATOR_FIELDS if op == name), name)
        assert "Chance Island:" in str(err) and f".{field} = " in str(err), str(err)
        result = None
    if result is None:
        assert calls == []
        after = {
            part: {f.name: getattr(getattr(clean_scene.chance_island, part), f.name)
                   for f, _ in field_specs(cls)}
            for part, cls in PARTS.items()
        }  # fmt: skip
        assert after == settings_before  # a refused value never reaches the settings
        return
    # Accepted: Blender clamped it into range, and what was generated is valid.
    assert result == {"FINISHED"}
    assert len(calls) == 1
    for part in PARTS:
        for f, spec in field_specs(PARTS[part]):
            v = getattr(calls[0].parts[part], f.name)
            if isinstance(v, float):
                assert math.isfinite(v)
            if spec.minimum is not None and not isinstance(v, str):
                assert spec.minimum <= v <= spec.maximum
