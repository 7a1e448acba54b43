"""Effect, rain and minimap settings; the trail's mix factors; the inset layout."""

from __future__ import annotations

import numpy as np
import pytest

from chance_island_addon.core import effects as fx
from chance_island_addon.core.island import PARTS, IslandParams
from chance_island_addon.core.params import field_specs
from chance_island_addon.core.post import (
    EFFECT_ORDER,
    EFFECT_TOGGLES,
    EffectsParams,
    MinimapParams,
    enabled_effects,
    inset_layout,
    parse_effects_list,
    trail_mix_factors,
)
from chance_island_addon.core.rain import RainParams, drop_count, rain_plain


def test_parts_registered_and_all_live():
    for part, cls in (
        ("rain", RainParams),
        ("effects", EffectsParams),
        ("minimap", MinimapParams),
    ):
        assert PARTS[part] is cls
        assert all(spec.live for _, spec in field_specs(cls)), part


def test_cli_names_asked_for():
    names = {
        spec.cli
        for cls in (RainParams, EffectsParams, MinimapParams)
        for _, spec in field_specs(cls)
    }
    assert {"rain", "rain-intensity", "motion-blur", "minimap"} <= names
    motion = next(s for f, s in field_specs(EffectsParams) if f.name == "motion_blur")
    assert [c[0] for c in motion.choices] == ["off", "shutter", "trail"]


def test_defaults_cost_nothing():
    p = IslandParams.from_values({})
    assert not p.rain.enabled and not p.minimap.enabled
    assert enabled_effects(p.effects) == [] and p.effects.motion_blur == "off"


@pytest.mark.parametrize(
    ("part", "field", "value"),
    [("rain", "intensity", 1.5), ("effects", "motion_blur", "fast"), ("minimap", "size", 2.0)],
)
def test_validation_names_field(part, field, value):
    with pytest.raises(ValueError, match=field):
        IslandParams.from_values({part: {field: value}})


def test_parse_effects_list():
    on = parse_effects_list("bloom, sepia")
    assert on == {n: n in ("bloom", "sepia") for n in EFFECT_TOGGLES}
    assert not any(parse_effects_list("none").values())
    assert parse_effects_list("grayscale")["greyscale"]
    with pytest.raises(ValueError, match="unknown effect 'glow'"):
        parse_effects_list("bloom,glow")
    with pytest.raises(ValueError):
        parse_effects_list(" , ")


def test_effect_order_documented():
    assert EFFECT_ORDER[0] == "rain" and EFFECT_ORDER[-1] == "minimap"
    assert EFFECT_ORDER.index("trail") < EFFECT_ORDER.index("bloom")
    e = EffectsParams(sepia=True, blur=True)
    assert enabled_effects(e) == ["blur", "sepia"]


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_trail_mix_chain_equals_normalised_weights(n):
    rng = np.random.default_rng(n)
    frames = rng.random((n, 4, 5, 4))  # newest first
    t = trail_mix_factors(n)
    acc = frames[n - 1] * 0.0 + rng.random((4, 5, 4))  # garbage before the oldest frame
    for k in range(n - 1, -1, -1):
        acc = acc * (1 - t[k]) + frames[k] * t[k]
    np.testing.assert_allclose(acc, fx.trail_blend(frames), atol=1e-12)
    assert t[-1] == 1.0


def test_inset_layout_corners():
    assert inset_layout(0.3, "TOP_RIGHT") == pytest.approx((0.33, 0.33))
    assert inset_layout(0.3, "BOTTOM_LEFT") == pytest.approx((-0.33, -0.33))
    x, y = inset_layout(0.3, "TOP_LEFT")
    assert x < 0 < y
    with pytest.raises(ValueError, match="corner"):
        inset_layout(0.3, "MIDDLE")


def test_drop_count_and_plain_rain():
    assert drop_count(RainParams(intensity=0.5, max_drops=1000)) == 500
    img = np.full((2, 2, 4), 0.2)
    r = np.array([[0.0, 1.0], [0.5, 0.0]])
    out = rain_plain(img, r, opacity=0.5, colour=(1.0, 1.0, 1.0))
    np.testing.assert_allclose(out[0, 0], img[0, 0])
    np.testing.assert_allclose(out[0, 1, :3], 0.6)
    np.testing.assert_allclose(out[..., 3], 0.2)
