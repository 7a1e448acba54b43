"""Rain drops outside the camera's view are not generated (frustum culling, issue 4).

The rain object is evaluated in its own view layer (the only one that sees it) with
culling on and off; each drop is a quad, its centre is the mean of its four corners.
"""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from bpy_extras.object_utils import world_to_camera_view  # noqa: E402
from mathutils import Vector  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import collections  # noqa: E402
from chance_island_addon.scene import rain as rain_scene  # noqa: E402
from chance_island_addon.ui import props  # noqa: E402

RAIN = {"enabled": True, "intensity": 1.0, "max_drops": 4000, "radius": 8.0}


def _drop_centres(scene) -> np.ndarray:
    """World positions of the evaluated drops, ``(n, 3)`` (one per quad)."""
    ob = collections.find_object(scene, rain_scene.ROLE)
    dg = rain_scene.rain_layer(scene).depsgraph
    dg.update()
    me = ob.evaluated_get(dg).data
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    assert len(me.polygons) * 4 == len(me.vertices)
    centres = co.reshape(-1, 4, 3).mean(axis=1)
    mw = np.array(ob.matrix_world)
    return centres @ mw[:3, :3].T + mw[:3, 3]


def _in_view(scene, points: np.ndarray) -> np.ndarray:
    cam = scene.camera
    ndc = np.array([tuple(world_to_camera_view(scene, cam, Vector(p))) for p in points])
    return (ndc[:, 0] > 0) & (ndc[:, 0] < 1) & (ndc[:, 1] > 0) & (ndc[:, 1] < 1) & (ndc[:, 2] > 0)


def _set_cull(scene, cull: bool) -> np.ndarray:
    scene.chance_island.rain.cull = cull  # live: sets the modifier inputs
    return _drop_centres(scene)


@pytest.mark.parametrize("frame", [1, 37])
def test_culling_removes_only_drops_outside_the_view(clean_scene, frame):
    scene = clean_scene
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    params = IslandParams.from_values({"terrain": {"size": 48, "seed": 3}, "rain": RAIN})
    props.write_params(scene, params)
    api.generate_island(scene, params)
    scene.frame_set(frame)  # the camera and the falling drops move with the frame

    every = _set_cull(scene, False)
    kept = _set_cull(scene, True)
    assert len(every) == 4000
    # A real share of the box lies behind or beside the camera: it is gone.
    assert len(kept) < 0.6 * len(every)
    visible = every[_in_view(scene, every)]
    assert len(visible) > 50  # the check below is not vacuous
    # Every visible drop is still there, at the same place.
    dist = np.linalg.norm(visible[:, None, :] - kept[None, :, :], axis=-1).min(axis=1)
    assert dist.max() < 1e-4
    # Culling only deletes: every kept drop is one of the unculled drops.
    back = np.linalg.norm(kept[:, None, :] - every[None, :, :], axis=-1).min(axis=1)
    assert back.max() < 1e-4
    print(
        f"frame {frame}: {len(every)} drops without culling, {len(kept)} with culling, "
        f"{len(visible)} in view"
    )
