"""Weather (rain's overcast, dim sun, wet ground), streak widths, the moon and the lamps:
the pure maths in core, and the node specs that must do the same."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from test_look_maths import _eval_simple

from chance_island_addon.core import gimbal, rain, sky
from chance_island_addon.core.rain import RainParams

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _spec(name: str) -> dict:
    with open(os.path.join(ROOT, "node_groups", name), encoding="utf-8") as fh:
        return json.load(fh)


def test_rain_sets_the_weather_and_clear_is_dry():
    assert rain.weather_of(RainParams()) == rain.Weather(0.0, 0.0)  # rain off: clear, dry
    wet = rain.weather_of(RainParams(enabled=True))
    assert wet.overcast >= 0.5 and wet.wetness >= 0.5  # the default rain is a rainy day
    custom = rain.weather_of(RainParams(enabled=True, overcast=0.3, wetness=0.2))
    assert (custom.overcast, custom.wetness) == (0.3, 0.2)
    with pytest.raises(ValueError):
        RainParams(overcast=1.5)


def test_clouds_dim_the_sun():
    el = math.radians(30.0)
    clear = float(sky.sun_strength(el, 5.0))
    assert float(sky.sun_strength(el, 5.0, overcast=0.0)) == clear
    assert float(sky.sun_strength(el, 5.0, overcast=1.0)) == pytest.approx(
        clear * (1 - rain.SUN_HIDDEN)
    )
    cloudy = float(sky.sun_strength(el, 5.0, overcast=RainParams().overcast))
    assert cloudy < 0.3 * clear


def test_overcast_sky_is_grey_and_even():
    zenith = np.array([0.05, 0.12, 0.35])
    sky_rgb = np.array([[1.2, 0.6, 0.2], [0.05, 0.12, 0.35], [0.3, 0.3, 0.4]])
    np.testing.assert_allclose(rain.overcast_sky(sky_rgb, zenith, 0.0), sky_rgb)
    cloud = rain.overcast_sky(sky_rgb, zenith, 1.0)
    saturation = lambda c: (c.max(-1) - c.min(-1)) / c.max(-1)  # noqa: E731
    assert (saturation(cloud) < 0.15).all() and (saturation(sky_rgb)[:2] > 0.6).all()
    # The bright glow by the sun is evened out: the spread of brightness shrinks.
    assert np.ptp(cloud.mean(-1)) < 0.5 * np.ptp(sky_rgb.mean(-1))


def test_wet_ground_is_darker_and_glossier():
    albedo, rough = np.array([0.62, 0.52, 0.34]), np.array(0.95)
    a, r = rain.wet_surface(albedo, rough, 0.0)
    np.testing.assert_allclose(a, albedo)
    assert r == pytest.approx(0.95)
    a, r = rain.wet_surface(albedo, rough, 1.0)
    np.testing.assert_allclose(a, albedo * rain.WET_ALBEDO)
    assert r == pytest.approx(rain.WET_ROUGHNESS)


def test_terrain_and_sky_specs_use_the_core_constants():
    terrain = _spec("ci_terrain.json")["nodes"]
    assert terrain["wet_colour"]["props"]["blend_type"] == "MULTIPLY"
    assert terrain["wet_colour"]["inputs"]["B"][:3] == pytest.approx([rain.WET_ALBEDO] * 3)
    assert terrain["wet_roughness"]["inputs"]["B"] == pytest.approx(rain.WET_ROUGHNESS)
    world = _spec("ci_sky.json")["nodes"]
    assert world["cloud_level"]["inputs"]["Value_001"] == pytest.approx(rain.OVERCAST_LEVEL[0])
    assert world["zenith_level"]["inputs"]["Value_001"] == pytest.approx(rain.OVERCAST_LEVEL[1])
    assert world["cloud_tint"]["outputs"]["Color"][:3] == pytest.approx(rain.OVERCAST_TINT)
    clear = world["clear"]["inputs"]
    assert clear["From Max"] == pytest.approx(rain.CLOUDS_HIDE)
    assert (clear["To Min"], clear["To Max"]) == (1.0, 0.0)
    assert rain.clear_share(0.0) == 1.0 and rain.clear_share(RainParams().overcast) == 0.0
    disc = world["moon_disc"]["inputs"]
    assert math.acos(disc["From Max"]) == pytest.approx(sky.MOON_RADIUS, rel=1e-2)
    assert disc["From Min"] < disc["From Max"]  # bright inside the radius
    assert world["moon_glow"]["inputs"]["Value_001"] == pytest.approx(sky.MOON_BRIGHTNESS)


def test_streaks_are_never_thinner_than_min_pixels():
    p = RainParams(min_pixels=1.5)
    d = np.array([0.2, 1.0, 5.0, 12.0, 20.0])
    for res in (160, 960, 3840):
        pixel_tan = rain.pixel_tangent(0.4663, res)
        sx, sy = rain.drop_scale(d, p, pixel_tan)
        width_px = p.drop_width * sx / (d * pixel_tan)
        length_px = p.drop_length * sy / (d * pixel_tan)
        assert (width_px >= 1.5 - 1e-9).all() and (
            length_px >= 1.5 * rain.LENGTH_PIXELS - 1e-9
        ).all()
        assert (sx >= 1).all() and (sy >= 1).all()  # never narrower than the real drop
    # Close to the camera at a high resolution the real width wins.
    sx, _ = rain.drop_scale(np.array([0.2]), p, rain.pixel_tangent(0.4663, 3840))
    assert sx[0] == 1.0


def test_moon_disc_direction_is_the_moon_lights():
    p = sky.SkyParams(time_of_day=23.0, day_length=200, sun_heading=-25.0)
    e = sky.driver_expressions(p)
    for frame in (1, 20, 70):
        t = sky.time_at_frame(p, frame)
        v = sky.moon_vector(t, p.latitude, p.sun_heading)
        np.testing.assert_allclose(v, -sky.sun_vector(t, p.latitude, p.sun_heading))
        x, _, z = sky.sun_euler(v)  # the moon light shines from where the disc is
        assert _eval_simple(e["moon_rot_x"], frame) == pytest.approx(x, abs=1e-7)
        assert math.cos(_eval_simple(e["moon_rot_z"], frame) - z) == pytest.approx(1.0)
        disc = [_eval_simple(e[f"moon_{c}"], frame) for c in "xyz"]
        np.testing.assert_allclose(disc, v, atol=1e-7)


def test_lamps_light_locally():
    """At night the orbiting light gives a quarter of a sun near it, far less than the moon
    on the island a camera distance away (Blender: irradiance = P / (4 pi^2 d^2))."""
    distance, power = 1000.0, 1.0
    p = gimbal.lamp_power(power, gimbal.ORBIT_REACH * distance)
    at = lambda d: p / (4 * math.pi**2 * d**2)  # noqa: E731
    assert at(gimbal.ORBIT_REACH * distance) == pytest.approx(power)
    assert at(distance) < 0.5 * sky.SkyParams().moon_strength
