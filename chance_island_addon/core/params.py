"""Parameter dataclasses: one frozen, validated record per part of the scene.

Every field carries its metadata (label, description, unit, range, choices) through
:func:`param`, so the CLI flags and the Blender properties are generated from one
definition and can never disagree with the validation done here.
"""

from __future__ import annotations

import dataclasses
import math
import struct
from typing import Any

__all__ = [
    "param",
    "ParamSpec",
    "field_specs",
    "validate_fields",
    "from_mapping",
]


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """What a parameter means and which values it accepts.

    Attributes
    ----------
    label:
        Short human name (panel label, CLI help).
    description:
        One sentence for tooltips and ``--help``.
    unit:
        Blender unit name: ``"NONE"``, ``"LENGTH"``, ``"ROTATION"``, ``"TIME"`` ...
    minimum, maximum:
        Hard inclusive bounds for numbers (``None``: unbounded).
    soft_max:
        Upper end of the slider in the UI (the hard bound still applies).
    choices:
        Allowed values of a string parameter, as ``(identifier, label, description)``.
    live:
        True when changing it needs no regeneration (applied to the scene at once).
    cli:
        Command-line flag name without the dashes (default: the field name, prefixed
        with the part name outside the terrain part, e.g. ``water-wave-height``).
    subtype:
        Blender property subtype of a text parameter (``"FILE_PATH"`` gives the file
        browser button), ``"NONE"`` otherwise.
    """

    label: str
    description: str
    unit: str = "NONE"
    minimum: float | None = None
    maximum: float | None = None
    soft_max: float | None = None
    choices: tuple[tuple[str, str, str], ...] = ()
    live: bool = False
    cli: str | None = None
    subtype: str = "NONE"


def param(default: Any, label: str, description: str, **spec: Any) -> Any:
    """Declare a dataclass field with its :class:`ParamSpec`.

    Parameters
    ----------
    default:
        Default value; its type (bool, int, float, str) is the field's type.
    label, description:
        See :class:`ParamSpec`.
    **spec:
        Further :class:`ParamSpec` attributes (``minimum``, ``maximum``, ``choices`` ...).

    Returns
    -------
    dataclasses.Field
        A field to assign in a frozen dataclass body.
    """
    return dataclasses.field(
        default=default, metadata={"spec": ParamSpec(label, description, **spec)}
    )


def field_specs(cls_or_obj: Any) -> list[tuple[dataclasses.Field, ParamSpec]]:
    """Return ``(field, spec)`` for every declared parameter of a params dataclass."""
    return [
        (f, f.metadata["spec"]) for f in dataclasses.fields(cls_or_obj) if "spec" in f.metadata
    ]


def _check_one(owner: str, f: dataclasses.Field, spec: ParamSpec, value: Any) -> None:
    default = f.default
    where = f"{owner}.{f.name}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where} = {value!r}: expected true or false")
        return
    if isinstance(default, (int, float)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where} = {value!r}: expected a number")
        if isinstance(default, int) and not isinstance(value, int):
            if not float(value).is_integer():
                raise ValueError(f"{where} = {value!r}: expected a whole number")
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{where} = {value!r}: expected a finite number")
        lo, hi = spec.minimum, spec.maximum
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            allowed = f"[{_fmt(lo)}, {_fmt(hi)}]"
            raise ValueError(f"{where} = {value!r}: allowed range is {allowed}")
        return
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f"{where} = {value!r}: expected text")
        if spec.choices and value not in {c[0] for c in spec.choices}:
            names = ", ".join(c[0] for c in spec.choices)
            raise ValueError(f"{where} = {value!r}: allowed values are {names}")


def _fmt(x: float | None) -> str:
    if x is None:
        return "unbounded"
    return f"{x:g}"


def _snap_float32(default: Any, spec: ParamSpec, value: Any) -> Any:
    """The float32 image of a bound or of the default (what a Blender property returns for
    it) → the bound or the default itself, so the panel's defaults grow the same island
    as the command line's (1.6 is 1.600000024 in a float property)."""
    if not isinstance(default, float) or not isinstance(value, float) or math.isnan(value):
        return value
    for bound in (spec.minimum, spec.maximum, default):
        if bound is not None and value != bound and value == _float32(bound):
            return float(bound)
    return value


def _float32(x: float) -> float:
    try:
        return struct.unpack("<f", struct.pack("<f", x))[0]
    except OverflowError:
        return x


def validate_fields(obj: Any) -> None:
    """Check every declared field of ``obj`` against its spec.

    Integer fields given as integral floats are converted in place (the dataclass is
    frozen, so ``object.__setattr__`` is used), so ``size=256.0`` becomes ``256``.

    Raises
    ------
    ValueError
        Naming the parameter, its value and the allowed range or values.
    """
    owner = type(obj).__name__
    for f, spec in field_specs(obj):
        value = getattr(obj, f.name)
        snapped = _snap_float32(f.default, spec, value)
        if snapped is not value:
            object.__setattr__(obj, f.name, snapped)
            value = snapped
        _check_one(owner, f, spec, value)
        if (
            isinstance(f.default, int)
            and not isinstance(f.default, bool)
            and isinstance(value, float)
        ):
            object.__setattr__(obj, f.name, int(value))


def from_mapping(cls: type, values: dict[str, Any]) -> Any:
    """Build a params dataclass from a mapping, ignoring keys it does not declare.

    Parameters
    ----------
    cls:
        The params dataclass.
    values:
        Name → value (e.g. read from a Blender PropertyGroup or argparse namespace).

    Returns
    -------
    object
        A validated instance of ``cls``.
    """
    names = {f.name for f, _ in field_specs(cls)}
    return cls(**{k: v for k, v in values.items() if k in names})
