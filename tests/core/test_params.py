"""Parameter records: validation messages, defaults, the island composite, exports."""

from __future__ import annotations

import dataclasses
import struct
import zlib

import numpy as np
import pytest

from chance_island_addon.core import params as core_params
from chance_island_addon.core.export import heightmap_png16, png16_bytes, quantize_heights
from chance_island_addon.core.island import PARTS, IslandParams, regenerating_fields


@dataclasses.dataclass(frozen=True)
class Demo:
    count: int = core_params.param(3, "Count", "How many", minimum=1, maximum=10)
    ratio: float = core_params.param(0.5, "Ratio", "A fraction", minimum=0.0, maximum=1.0)
    on: bool = core_params.param(True, "On", "Switch")
    mode: str = core_params.param(
        "A", "Mode", "Pick one", choices=(("A", "A", ""), ("B", "B", ""))
    )

    def __post_init__(self):
        core_params.validate_fields(self)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"count": 0}, r"Demo.count = 0: allowed range is \[1, 10\]"),
        ({"count": 11}, r"Demo.count = 11"),
        ({"count": 2.5}, r"Demo.count = 2.5: expected a whole number"),
        ({"count": "3"}, r"Demo.count = '3': expected a number"),
        ({"count": True}, r"Demo.count = True: expected a number"),
        ({"ratio": float("nan")}, r"Demo.ratio = nan: expected a finite number"),
        ({"ratio": -0.1}, r"Demo.ratio = -0.1: allowed range is \[0, 1\]"),
        ({"on": 1}, r"Demo.on = 1: expected true or false"),
        ({"mode": "C"}, r"Demo.mode = 'C': allowed values are A, B"),
        ({"mode": 3}, r"Demo.mode = 3: expected text"),
    ],
)
def test_validation_names_parameter_value_and_range(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        Demo(**kwargs)


def test_integral_float_becomes_int_and_records_are_frozen():
    demo = Demo(count=4.0)
    assert demo.count == 4 and isinstance(demo.count, int)
    with pytest.raises(dataclasses.FrozenInstanceError):
        demo.count = 5


def test_every_part_field_is_declared_with_a_spec_and_valid_default():
    for part, cls in PARTS.items():
        cls()  # defaults validate
        specs = core_params.field_specs(cls)
        assert specs, part
        for f, spec in specs:
            assert isinstance(f.default, (bool, int, float, str)), (part, f.name)
            assert spec.label and spec.description.strip(), (part, f.name)
            if isinstance(f.default, (int, float)) and not isinstance(f.default, bool):
                assert spec.minimum is not None and spec.maximum is not None, (part, f.name)


def test_island_params_from_values_and_replace():
    island = IslandParams.from_values({"terrain": {"size": 64, "seed": 9}})
    assert island.terrain.size == 64 and island.terrain.seed == 9
    other = island.replace("terrain", seed=10)
    assert other.terrain.seed == 10 and island.terrain.seed == 9
    with pytest.raises(ValueError, match="TerrainParams.size"):
        IslandParams.from_values({"terrain": {"size": 3}})
    with pytest.raises(ValueError, match="unknown island part"):
        IslandParams({"nope": None})
    assert "size" in regenerating_fields("terrain")


def _decode_png16(data: bytes) -> np.ndarray:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        assert crc == zlib.crc32(kind + body)
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (16, 0)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, 1 + width * 2)
    assert (raw[:, 0] == 0).all()
    return raw[:, 1:].copy().view(">u2").astype(np.uint16)


def test_png16_round_trip_and_mapping():
    values = np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000
    np.testing.assert_array_equal(_decode_png16(png16_bytes(values)), values)
    heights = np.array([[-10.0, 0.0], [5.0, 30.0]], dtype=np.float32)
    q, mapping = quantize_heights(heights)
    assert q.min() == 0 and q.max() == 65535
    np.testing.assert_allclose(mapping.to_metres(q), heights, atol=40 / 65535)
    data, _ = heightmap_png16(heights)
    # North (+Y, the last row) is the top row of the image.
    np.testing.assert_array_equal(_decode_png16(data), q[::-1])
    assert "0 = -10.000 m, 65535 = 30.000 m" in mapping.describe()
    flat, _ = quantize_heights(np.zeros((2, 2), dtype=np.float32))
    assert (flat == 0).all()


def test_float32_image_of_a_default_is_the_default():
    # A Blender float property holds 1.6 as 1.600000024: read back, it must grow the same
    # island as the command line's 1.6.
    import struct

    from chance_island_addon.core.terrain import TerrainParams

    default = TerrainParams().erosion_strength
    as_float32 = struct.unpack("<f", struct.pack("<f", default))[0]
    assert as_float32 != default  # the default is not exact in float32
    assert TerrainParams(erosion_strength=as_float32).erosion_strength == default
    assert TerrainParams(erosion_strength=as_float32 * 1.01).erosion_strength != default
