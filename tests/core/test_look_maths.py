"""Sky, water and lighting settings and their maths (no bpy)."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from chance_island_addon.core import sky
from chance_island_addon.core.island import PARTS, IslandParams
from chance_island_addon.core.shading import SHADING_INDEX, LightingParams, light_scale
from chance_island_addon.core.sky import SkyParams
from chance_island_addon.core.water import WAVES, WaterParams, wave_height_at

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_parts_registered_with_cli_names_and_live_flags():
    assert PARTS["sky"] is SkyParams and PARTS["water"] is WaterParams
    assert PARTS["lighting"] is LightingParams
    from chance_island_addon.core.params import field_specs

    specs = {f.name: s for f, s in field_specs(SkyParams)}
    assert specs["time_of_day"].cli == "time-of-day" and specs["time_of_day"].live
    assert specs["day_length"].cli == "day-length" and specs["day_length"].live
    lspecs = {f.name: s for f, s in field_specs(LightingParams)}
    assert lspecs["shading_model"].cli == "shading" and lspecs["shading_model"].live
    assert [c[0] for c in lspecs["shading_model"].choices] == ["PBR", "PHONG", "GOURAUD"]
    assert SHADING_INDEX == {"PBR": 0, "PHONG": 1, "GOURAUD": 2}


@pytest.mark.parametrize(
    "part, field, value",
    [("sky", "time_of_day", 25.0), ("sky", "day_length", 0), ("water", "wave_height", -1.0)],
)
def test_validation_names_the_field(part, field, value):
    with pytest.raises(ValueError, match=field):
        IslandParams.from_values({part: {field: value}})


def test_sun_path_rises_east_culminates_south_sets_west():
    assert sky.sun_elevation(12.0) == pytest.approx(math.radians(90 - 40 + 15))
    east, north, up = sky.sun_vector(12.0)
    assert north < 0 and abs(east) < 1e-12 and up > 0  # south at noon
    assert sky.sun_vector(8.0)[0] > 0  # morning: east
    assert sky.sun_vector(17.0)[0] < 0  # evening: west
    assert sky.sun_elevation(0.0) < 0  # midnight: below the horizon
    hours = np.linspace(0, 24, 97)
    v = sky.sun_vector(hours)
    np.testing.assert_allclose(np.linalg.norm(v, axis=-1), 1.0, atol=1e-12)


def test_golden_hour_default_and_hour_for_elevation():
    p = SkyParams()
    el = math.degrees(float(sky.sun_elevation(p.time_of_day, p.latitude)))
    assert 3.0 < el < 10.0, el
    t = sky.hour_for_elevation(el, p.latitude)
    assert t == pytest.approx(p.time_of_day)
    with pytest.raises(ValueError):
        sky.hour_for_elevation(80.0, 40.0)


def test_sun_light_follows_elevation():
    assert sky.sun_strength(-0.01, 4.0) == 0.0  # below the horizon: no direct sunlight
    assert sky.sun_strength(0.0, 4.0) == 0.0
    assert sky.sun_strength(math.radians(30), 4.0) == pytest.approx(4.0)
    low, high = sky.sun_colour(math.radians(3)), sky.sun_colour(math.radians(60))
    assert low[0] / low[2] > 2.0 * high[0] / high[2]  # warm at sunset
    assert sky.moon_strength(math.radians(-20), 0.1) == pytest.approx(0.1)
    assert sky.moon_strength(math.radians(20), 0.1) == 0.0
    assert sky.night_factor(math.radians(-20)) == 1.0 and sky.night_factor(0.3) == 0.0


def test_time_at_frame_and_euler():
    p = SkyParams(time_of_day=6.0, day_length=240)
    assert sky.time_at_frame(p, 1) == 6.0
    assert sky.time_at_frame(p, 61) == pytest.approx(12.0)
    assert sky.time_at_frame(p, 241) == pytest.approx(6.0)
    assert sky.time_at_frame(SkyParams(animate=False, time_of_day=9.0), 100) == 9.0
    d = sky.sun_vector(15.0)
    x, _, z = sky.sun_euler(d)
    minus_z = np.array([-math.sin(z) * math.sin(x), math.cos(z) * math.sin(x), -math.cos(x)])
    np.testing.assert_allclose(minus_z, -d, atol=1e-12)


def _eval_simple(expr: str, frame: float, overcast: float = 0.0) -> float:
    """Evaluate a driver expression with Python's maths (same functions as Blender's).

    ``overcast`` is the one driver variable (the sun's energy reads the weather).
    """

    def clamp(x, a, b):
        return min(max(x, a), b)

    def smoothstep(a, b, x):
        t = clamp((x - a) / (b - a), 0.0, 1.0)
        return t * t * (3 - 2 * t)

    env = {k: getattr(math, k) for k in ("sin", "cos", "asin", "acos", "atan2", "sqrt")}
    env.update(clamp=clamp, smoothstep=smoothstep, frame=frame, pi=math.pi)
    env[sky.OVERCAST_VARIABLE] = overcast
    return eval(expr, {"__builtins__": {}}, env)  # noqa: S307 - our own strings


@pytest.mark.parametrize("frame", [1, 37, 150, 333])
def test_driver_expressions_equal_the_numeric_model(frame):
    p = SkyParams(time_of_day=5.0, day_length=400, latitude=30.0, sun_heading=-50.0)
    e = sky.driver_expressions(p)
    t = sky.time_at_frame(p, frame)
    el = float(sky.sun_elevation(t, p.latitude))
    assert _eval_simple(e["elevation"], frame) == pytest.approx(el, abs=1e-7)
    az = float(sky.sun_azimuth(t, p.latitude, p.sun_heading))
    assert math.cos(_eval_simple(e["azimuth"], frame) - az) == pytest.approx(1.0, abs=1e-9)
    x, _, z = sky.sun_euler(sky.sun_vector(t, p.latitude, p.sun_heading))
    assert _eval_simple(e["sun_rot_x"], frame) == pytest.approx(x, abs=1e-7)
    assert math.cos(_eval_simple(e["sun_rot_z"], frame) - z) == pytest.approx(1.0, abs=1e-9)
    assert _eval_simple(e["sun_energy"], frame) == pytest.approx(
        float(sky.sun_strength(el, p.sun_strength)), abs=1e-6
    )
    assert _eval_simple(e["sun_energy"], frame, overcast=0.7) == pytest.approx(
        float(sky.sun_strength(el, p.sun_strength, overcast=0.7)), abs=1e-6
    )
    moon = [_eval_simple(e[f"moon_{c}"], frame) for c in "xyz"]
    np.testing.assert_allclose(moon, sky.moon_vector(t, p.latitude, p.sun_heading), atol=1e-7)
    rgb = [_eval_simple(e[f"sun_{c}"], frame) for c in "rgb"]
    np.testing.assert_allclose(rgb, sky.sun_colour(el), atol=1e-6)
    fill = [_eval_simple(e[f"fill_{c}"], frame) for c in "rgb"]
    np.testing.assert_allclose(fill, sky.sky_fill(el, p.sky_strength), atol=1e-6)


def test_waves_reference():
    p = WaterParams()
    assert sum(w[2] for w in WAVES) == pytest.approx(1.0)
    x = np.linspace(-500, 500, 101)
    z0 = wave_height_at(x, 0.0 * x, 0.0, p.wave_height, p.wave_speed)
    z1 = wave_height_at(x, 0.0 * x, 2.0, p.wave_height, p.wave_speed)
    assert np.abs(z0).max() <= p.wave_height + 1e-9
    assert np.abs(z1 - z0).mean() > 0.1 * p.wave_height  # it moves
    assert np.all(wave_height_at(x, x, 3.0, 0.0, p.wave_speed) == 0.0)


def test_light_scale():
    assert light_scale("SUN") == pytest.approx(1 / math.pi)
    assert light_scale("POINT") == light_scale("SPOT") == pytest.approx(1 / (4 * math.pi**2))
    with pytest.raises(ValueError):
        light_scale("AREA")


def test_phong_terms_specs_are_the_same_equations():
    """The per-pixel (shader) and per-vertex (geometry nodes) specs share every node."""
    with open(os.path.join(ROOT, "node_groups", "ci_blinn_phong_terms.json")) as fh:
        shader = json.load(fh)
    with open(os.path.join(ROOT, "node_groups", "ci_blinn_phong_terms_gn.json")) as fh:
        geometry = json.load(fh)
    assert shader["tree_type"] == "ShaderNodeTree"
    assert geometry["tree_type"] == "GeometryNodeTree"
    for key in ("nodes", "links", "interface"):
        assert shader[key] == geometry[key]


def test_twilight_and_lamps_follow_the_sun():
    deg = math.radians
    assert sky.twilight_factor(deg(20)) == 0.0 and sky.twilight_factor(deg(-30)) == 0.0
    assert sky.twilight_factor(deg(-4)) == pytest.approx(1.0)
    assert sky.lamp_factor(deg(40)) == pytest.approx(sky.LAMP_DAY)
    assert sky.lamp_factor(deg(-20)) == pytest.approx(1.0)
    assert sky.lamp_factor(deg(30)) < sky.lamp_factor(deg(1)) < sky.lamp_factor(deg(-5))
    e = sky.driver_expressions(sky.SkyParams(time_of_day=6.0, day_length=96))
    for frame in (1, 10, 30, 60, 90):
        t = sky.time_at_frame(sky.SkyParams(time_of_day=6.0, day_length=96), frame)
        el = float(sky.sun_elevation(t, 40.0))
        assert _eval_simple(e["lamps"], frame) == pytest.approx(sky.lamp_factor(el), abs=1e-7)
        assert _eval_simple(e["depression"], frame) == pytest.approx(-el, abs=1e-7)


def test_sky_fill_is_blue_by_day_and_fades_at_night():
    """The Phong models' sky ambient: bluer than the sun, stronger at noon than at golden
    hour, gone in deep night, and scaled with the sky's strength."""
    noon, golden, night = (sky.sky_fill(math.radians(d)) for d in (65.0, 15.0, -12.0))
    assert noon[2] > noon[1] > noon[0] > 0.2
    assert np.all(golden < noon) and golden[0] > 0.1
    np.testing.assert_allclose(night, 0.0, atol=1e-9)
    np.testing.assert_allclose(sky.sky_fill(0.5, 0.2), 2.0 * sky.sky_fill(0.5, 0.1))


def test_driver_expressions_fit_blenders_buffer():
    """Blender keeps 255 characters of an expression: a UI float must not overflow it."""
    p = sky.SkyParams(
        time_of_day=18.399999619, day_length=7, latitude=-33.3333333, sun_heading=12.3456789
    )
    for key, expr in sky.driver_expressions(p, frame_start=100001).items():
        assert len(expr) <= sky.MAX_EXPRESSION, (key, len(expr))


def _map_range(node: dict, x: float) -> float:
    """Blender's Map Range (float) as the spec sets it: its interpolation type and range."""
    inputs = node.get("inputs", {})
    lo, hi = inputs.get("From Min", 0.0), inputs.get("From Max", 1.0)
    to_lo, to_hi = inputs.get("To Min", 0.0), inputs.get("To Max", 1.0)
    kind = node.get("props", {}).get("interpolation_type", "LINEAR")
    t = min(max((x - lo) / (hi - lo), 0.0), 1.0)  # clamped (Blender's default)
    shaped = {
        "LINEAR": t,
        "SMOOTHSTEP": t * t * (3 - 2 * t),
        "SMOOTHERSTEP": t * t * t * (t * (t * 6 - 15) + 10),
    }[kind]
    return to_lo + shaped * (to_hi - to_lo)


MATH = {
    "ADD": lambda a, b: a + b,
    "SUBTRACT": lambda a, b: a - b,
    "MULTIPLY": lambda a, b: a * b,
    "MINIMUM": min,
    "MAXIMUM": max,
}


def test_sky_spec_shapes_the_blue_hour_as_the_core_does():
    """Evaluate the spec's twilight nodes (their types, operation, links) as Blender would."""
    spec = json.load(open(os.path.join(ROOT, "node_groups", "ci_sky.json")))
    nodes = spec["nodes"]
    feeds = {(b, sb): (a, sa) for a, sa, b, sb in spec["links"]}

    def value(key: str, below: float) -> float:
        node = nodes[key]
        if key == "depression":  # the sun's angle below the horizon
            return below
        if node["bl_idname"] == "ShaderNodeMapRange":
            return _map_range(node, value(feeds[(key, "Value")][0], below))
        assert node["bl_idname"] == "ShaderNodeMath", key
        args = [
            value(feeds[(key, sock)][0], below)
            if (key, sock) in feeds
            else node.get("inputs", {}).get(sock, 0.5)
            for sock in ("Value", "Value_001")
        ]
        return MATH[node.get("props", {}).get("operation", "ADD")](*args)

    # Every quarter degree from 2 deg above the horizon to 20 below: each ramp (rise 0-1 deg,
    # fall 7-16 deg) is sampled off its midpoint too, where LINEAR and SMOOTHSTEP differ.
    for below in np.radians(np.arange(-2.0, 20.01, 0.25)):
        expected = float(sky.twilight_factor(-below))
        assert value("twilight", below) == pytest.approx(expected, abs=1e-6), below
    assert value("twilight", np.radians(5.0)) == pytest.approx(1.0)


def test_far_sea_ring_meets_the_grid_and_reaches_the_horizon():
    from chance_island_addon.core.water import far_sea_rings

    half, radius = 3000.0, 1.0e6
    v, q = far_sea_rings(half, radius)
    assert v.shape == (64 * 8, 3) and q.shape == (64 * 7, 4)
    inner = v[:64, :2]
    # Loop 0 lies on the square border of the grid, corners included.
    assert np.allclose(np.abs(inner).max(axis=1), half)
    assert {(round(x), round(y)) for x, y in inner} >= {
        (3000, 3000),
        (-3000, 3000),
        (3000, -3000),
        (-3000, -3000),
    }
    r = np.hypot(v[:, 0], v[:, 1]).reshape(8, 64)
    assert np.allclose(r[-1], radius) and (np.diff(r, axis=0) > 0).all()
    # Every quad is counter-clockwise seen from above (faces point up).
    a, b, c = v[q[:, 0], :2], v[q[:, 1], :2], v[q[:, 2], :2]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (cross > 0).all()
    with pytest.raises(ValueError):
        far_sea_rings(half, 4000.0)


def test_exposure_by_the_hour_and_its_driver_agree():
    """Noon and night at AgX's own exposure, more with the sun low;
    the driver's expression (evaluated here as Blender's simple expressions would) is
    the numpy curve."""
    import math

    from chance_island_addon.core import sky

    assert float(sky.exposure(math.radians(65.0))) == pytest.approx(sky.EXPOSURE)
    assert float(sky.exposure(math.radians(5.0))) == pytest.approx(sky.EXPOSURE_LOW)
    assert float(sky.exposure(math.radians(-30.0))) == pytest.approx(sky.EXPOSURE_NIGHT)
    params = sky.SkyParams(day_length=48)
    expr = sky.driver_expressions(params)["exposure"]
    assert len(expr) < sky.MAX_EXPRESSION

    def smoothstep(a, b, x):
        t = min(max((x - a) / (b - a), 0.0), 1.0)
        return t * t * (3 - 2 * t)

    for frame in (1, 7, 13, 20, 31, 44):
        env = {"frame": frame, "cos": math.cos, "sin": math.sin, "smoothstep": smoothstep}
        hour = sky.time_at_frame(params, frame, 1)
        el = float(sky.sun_elevation(hour, params.latitude))
        assert eval(expr, env) == pytest.approx(float(sky.exposure(el)), abs=1e-6)
