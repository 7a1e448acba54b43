"""Blinn-Phong lighting of the seed (section 4.1, equations 1-6), as a numpy reference.

The Blender side builds these equations as shader nodes (the *Phong* shading model,
per pixel) and as a per-vertex colour attribute (the *Gouraud* model). This module is
the reference those node trees are checked against in pixel tests, so it follows the
seed's equations literally and documents every choice the seed leaves open.

Conventions
-----------
- Every vector argument is an array of shape ``(..., 3)``; leading axes broadcast, so
  one call shades a whole image or mesh. Colours are linear RGB, shape ``(..., 3)``.
- ``light_dir`` in the equations is the unit vector **from the surface towards the
  light** (so ``normal . light_dir > 0`` on the lit side), as in the seed's equation 1.
  :class:`Light.direction` instead is the direction the light *travels* (Blender's sun
  and spot lights shine along their local -Z); ``light_dir = -Light.direction``.
- Nothing is clamped to [0, 1]: Blender renders in scene-linear HDR and the colour
  management view transform maps the result to the display.

Equations (seed numbering)::

    (1) diffuse     = max(n . l, 0) * material_colour * light_colour
    (2) half_vector = normalize(l + v)
    (3) v           = normalize(eye_position - object_position)
    (4) k           = max(n . half_vector, 0) ** shininess
    (5) specular    = k * material_specular_colour * light_colour
    (6) colour      = (emissive + diffuse + ambient) * tex_colour + specular
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from .params import param, validate_fields

__all__ = [
    "Light",
    "PhongMaterial",
    "normalize",
    "diffuse",
    "half_vector",
    "view_direction",
    "specular",
    "light_vectors",
    "spot_factor",
    "attenuation",
    "shade_terms",
    "shade",
    "interpolate_barycentric",
    "shade_gouraud",
    "shade_phong",
    "triangle_barycentrics",
]

_EPS = 1e-12

LIGHT_KINDS = (
    ("SUN", "Directional (Sun)", "Parallel light from one direction (seed: directional)"),
    ("POINT", "Point", "Light from a point, in every direction"),
    ("SPOT", "Spot", "Light from a point, inside a cone"),
)


@dataclasses.dataclass(frozen=True)
class Light:
    """One light source for :func:`shade`.

    The kind identifiers are Blender's light types so the scene builders can map
    them one to one (``SUN`` is the seed's *directional* light).

    Attributes
    ----------
    kind:
        ``"SUN"``, ``"POINT"`` or ``"SPOT"``.
    colour:
        Linear RGB of the light (``light_c`` before ``intensity``).
    intensity:
        Scalar multiplier: the light colour used in equations 1 and 5 is
        ``colour * intensity * attenuation * spot_factor``.
    direction:
        Direction the light travels (SUN and SPOT); normalised on use.
        Blender: the light object's local -Z axis in world space.
    position:
        World position (POINT and SPOT).
    ambient:
        Constant ambient colour this light adds (the seed's "ambient is a light
        constant"); not attenuated, not masked by the spot cone, not tinted by the
        material (it is multiplied by ``tex_colour`` in equation 6 like the rest).
    spot_angle:
        Full cone angle in radians (Blender's ``spot_size``).
    spot_blend:
        Softness of the cone edge in [0, 1] (Blender's ``spot_blend``): 0 is a hard
        edge, 1 fades from the axis to the edge. See :func:`spot_factor`.
    attenuation:
        ``(constant, linear, quadratic)`` coefficients for POINT and SPOT lights:
        the light colour is divided by ``constant + linear*d + quadratic*d**2`` where
        ``d`` is the distance to the light. The default ``(1, 0, 0)`` means no
        distance falloff (the seed does not attenuate); ``(0, 0, 1)`` is the physical
        inverse-square law that Blender's own point lights follow.
    """

    kind: str = param("SUN", "Kind", "Type of light", choices=LIGHT_KINDS)
    colour: tuple[float, float, float] = param((1.0, 1.0, 1.0), "Colour", "Light colour")
    intensity: float = param(1.0, "Intensity", "Multiplier of the light colour", minimum=0.0)
    direction: tuple[float, float, float] = param(
        (0.0, 0.0, -1.0), "Direction", "Direction the light travels (sun, spot)"
    )
    position: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), "Position", "Light position (point, spot)"
    )
    ambient: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), "Ambient", "Constant ambient colour added by this light"
    )
    spot_angle: float = param(
        np.pi / 4,
        "Spot Size",
        "Full cone angle of a spot light",
        unit="ROTATION",
        minimum=0.0,
        maximum=np.pi,
    )
    spot_blend: float = param(
        0.15, "Spot Blend", "Softness of the spot cone edge", minimum=0.0, maximum=1.0
    )
    attenuation: tuple[float, float, float] = param(
        (1.0, 0.0, 0.0), "Attenuation", "Constant, linear, quadratic distance falloff"
    )

    def __post_init__(self) -> None:
        validate_fields(self)
        for name in ("colour", "direction", "position", "ambient", "attenuation"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"Light.{name} = {getattr(self, name)!r}: expected 3 numbers")
            # Store plain tuples so the record stays hashable and comparable.
            object.__setattr__(self, name, tuple(float(x) for x in value))
        if self.kind in ("SUN", "SPOT") and np.linalg.norm(self.direction) < _EPS:
            raise ValueError(f"Light.direction = {self.direction!r}: must not be zero")
        if min(self.attenuation) < 0 or sum(self.attenuation) <= 0:
            raise ValueError(
                f"Light.attenuation = {self.attenuation!r}: coefficients must be >= 0, "
                "not all zero"
            )


@dataclasses.dataclass(frozen=True)
class PhongMaterial:
    """Material terms of equations 1, 5 and 6.

    Attributes
    ----------
    colour:
        Diffuse colour (``material_c``).
    specular_colour:
        Specular colour (``material_spec.colour``).
    shininess:
        Blinn-Phong exponent (``material_shininess``); larger is a smaller, sharper
        highlight.
    emissive:
        Glow colour (``material_e``), added before the texture multiply.
    """

    colour: tuple[float, float, float] = param((0.8, 0.8, 0.8), "Colour", "Diffuse colour")
    specular_colour: tuple[float, float, float] = param(
        (1.0, 1.0, 1.0), "Specular", "Specular colour"
    )
    shininess: float = param(32.0, "Shininess", "Specular exponent", minimum=0.0, maximum=10000.0)
    emissive: tuple[float, float, float] = param((0.0, 0.0, 0.0), "Emissive", "Glow colour")

    def __post_init__(self) -> None:
        validate_fields(self)
        for name in ("colour", "specular_colour", "emissive"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(
                    f"PhongMaterial.{name} = {getattr(self, name)!r}: expected 3 numbers"
                )
            object.__setattr__(self, name, tuple(float(x) for x in value))


# --------------------------------------------------------------------------- helpers


def normalize(v: np.ndarray) -> np.ndarray:
    """Return ``v / |v|`` along the last axis; zero vectors stay zero (no NaN).

    Parameters
    ----------
    v:
        Array of shape ``(..., 3)``.
    """
    v = np.asarray(v, dtype=float)
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    # Guard against 0/0 so a degenerate normal shades black instead of poisoning
    # a whole image with NaN.
    return v / np.maximum(length, _EPS)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product along the last axis, keeping it (shape ``(..., 1)``) for broadcasting."""
    return np.sum(np.asarray(a, float) * np.asarray(b, float), axis=-1, keepdims=True)


# ------------------------------------------------------------------ equations 1 - 5


def diffuse(
    normal: np.ndarray,
    light_dir: np.ndarray,
    material_colour: np.ndarray,
    light_colour: np.ndarray,
) -> np.ndarray:
    """Equation 1: ``max(n . l, 0) * material_colour * light_colour``.

    Parameters
    ----------
    normal:
        Unit surface normals, ``(..., 3)``.
    light_dir:
        Unit vectors from the surface towards the light, ``(..., 3)``.
    material_colour, light_colour:
        RGB, broadcastable to ``(..., 3)``.

    Returns
    -------
    numpy.ndarray
        Diffuse RGB, ``(..., 3)``.
    """
    return np.maximum(_dot(normal, light_dir), 0.0) * material_colour * light_colour


def view_direction(eye_position: np.ndarray, object_position: np.ndarray) -> np.ndarray:
    """Equation 3: ``normalize(eye_position - object_position)``.

    Parameters
    ----------
    eye_position:
        Camera position, ``(3,)`` or broadcastable to ``object_position``.
    object_position:
        Shaded points, ``(..., 3)``.
    """
    return normalize(np.asarray(eye_position, float) - np.asarray(object_position, float))


def half_vector(light_dir: np.ndarray, view_dir: np.ndarray) -> np.ndarray:
    """Equation 2: ``normalize(light_dir + view_dir)`` (Blinn's half vector).

    Parameters
    ----------
    light_dir, view_dir:
        Unit vectors from the surface towards the light and the eye, ``(..., 3)``.
    """
    return normalize(np.asarray(light_dir, float) + np.asarray(view_dir, float))


def specular(
    normal: np.ndarray,
    half: np.ndarray,
    shininess: float,
    specular_colour: np.ndarray,
    light_colour: np.ndarray,
) -> np.ndarray:
    """Equations 4 and 5: ``max(n . h, 0) ** shininess * spec_colour * light_colour``.

    The seed writes ``max(n . h)``; the missing second argument is 0, as in
    equation 1. There is no ``n . l > 0`` test, following the seed: with a finite
    shininess the highlight on the unlit side is negligible, and keeping the
    equation literal keeps the node tree and this reference identical.

    Parameters
    ----------
    normal:
        Unit normals, ``(..., 3)``.
    half:
        Half vectors from :func:`half_vector`, ``(..., 3)``.
    shininess:
        Exponent (``material_shininess``).
    specular_colour, light_colour:
        RGB, broadcastable to ``(..., 3)``.

    Returns
    -------
    numpy.ndarray
        Specular RGB, ``(..., 3)``.
    """
    k = np.maximum(_dot(normal, half), 0.0) ** shininess
    return k * specular_colour * light_colour


# ------------------------------------------------------------- light geometry


def spot_factor(cos_angle: np.ndarray, spot_angle: float, spot_blend: float) -> np.ndarray:
    """Smooth cone mask of a spot light, Blender's classic spot formula.

    With ``c0 = cos(spot_angle / 2)`` (the cone edge) and ``t = (cos_angle - c0) /
    ((1 - c0) * spot_blend)``, the factor is ``smoothstep(clip(t, 0, 1))`` =
    ``3t^2 - 2t^3``: 0 outside the cone, 1 well inside, and a smooth ramp over the
    outer ``spot_blend`` fraction of the cone (measured in cosine). ``spot_blend == 0``
    is a hard edge (1 strictly inside the cone, else 0).

    Parameters
    ----------
    cos_angle:
        Cosine of the angle between the spot axis and the direction from the light
        to the point, any shape.
    spot_angle:
        Full cone angle in radians.
    spot_blend:
        Edge softness in [0, 1].

    Returns
    -------
    numpy.ndarray
        Factor in [0, 1], same shape as ``cos_angle``.
    """
    cos_angle = np.asarray(cos_angle, float)
    c0 = np.cos(spot_angle / 2.0)
    width = (1.0 - c0) * spot_blend
    if width <= _EPS:
        return (cos_angle > c0).astype(float)
    t = np.clip((cos_angle - c0) / width, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def attenuation(distance: np.ndarray, coefficients: Sequence[float]) -> np.ndarray:
    """Distance falloff ``1 / (constant + linear*d + quadratic*d**2)``.

    Parameters
    ----------
    distance:
        Distances to the light, any shape.
    coefficients:
        ``(constant, linear, quadratic)``, see :class:`Light`.
    """
    kc, kl, kq = coefficients
    d = np.asarray(distance, float)
    return 1.0 / np.maximum(kc + kl * d + kq * d * d, _EPS)


def light_vectors(light: Light, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Direction towards the light and the light colour arriving at each point.

    Parameters
    ----------
    light:
        The light.
    points:
        Shaded positions, ``(..., 3)``.

    Returns
    -------
    light_dir : numpy.ndarray
        Unit vectors from each point towards the light, ``(..., 3)``.
    light_colour : numpy.ndarray
        ``colour * intensity`` times attenuation and spot factor, ``(..., 3)``.
    """
    points = np.asarray(points, float)
    base = np.asarray(light.colour) * light.intensity
    if light.kind == "SUN":
        l_dir = np.broadcast_to(-normalize(np.asarray(light.direction)), points.shape)
        return l_dir, np.broadcast_to(base, points.shape)
    to_light = np.asarray(light.position) - points
    dist = np.linalg.norm(to_light, axis=-1, keepdims=True)
    l_dir = to_light / np.maximum(dist, _EPS)
    factor = attenuation(dist, light.attenuation)
    if light.kind == "SPOT":
        axis = normalize(np.asarray(light.direction))
        # Angle between the spot axis and the ray light -> point (= -l_dir).
        factor = factor * spot_factor(_dot(-l_dir, axis), light.spot_angle, light.spot_blend)
    return l_dir, base * factor


# ------------------------------------------------------------------- equation 6


def shade_terms(
    points: np.ndarray,
    normals: np.ndarray,
    eye_position: np.ndarray,
    material: PhongMaterial,
    lights: Light | Sequence[Light],
) -> tuple[np.ndarray, np.ndarray]:
    """The two parts of equation 6 before the texture multiply.

    Returns ``(lit, spec)`` with ``lit = emissive + sum(diffuse) + sum(ambient)`` and
    ``spec = sum(specular)``, so that ``colour = lit * tex_colour + spec``. Kept
    apart because Gouraud shading interpolates them per vertex while the texture is
    sampled per pixel. Arguments as for :func:`shade`.

    Returns
    -------
    lit, spec : numpy.ndarray
        Each ``(..., 3)``.
    """
    if isinstance(lights, Light):
        lights = [lights]
    points = np.asarray(points, float)
    normals = normalize(np.broadcast_to(np.asarray(normals, float), points.shape))
    v_dir = view_direction(eye_position, points)
    mat_c = np.asarray(material.colour)
    spec_c = np.asarray(material.specular_colour)
    lit = np.zeros(points.shape) + np.asarray(material.emissive)
    spec = np.zeros(points.shape)
    for light in lights:
        l_dir, l_col = light_vectors(light, points)
        lit = lit + diffuse(normals, l_dir, mat_c, l_col) + np.asarray(light.ambient)
        h = half_vector(l_dir, v_dir)
        spec = spec + specular(normals, h, material.shininess, spec_c, l_col)
    return lit, spec


def shade(
    points: np.ndarray,
    normals: np.ndarray,
    eye_position: np.ndarray,
    material: PhongMaterial,
    lights: Light | Sequence[Light],
    tex_colour: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Equation 6 for any number of lights, vectorised over points.

    ``colour = (emissive + sum(diffuse) + sum(ambient)) * tex_colour + sum(specular)``

    The emissive term is counted once; diffuse, ambient and specular are summed over
    the lights (the seed shades one light per pass and adds them).

    Parameters
    ----------
    points:
        World positions, ``(..., 3)``.
    normals:
        Surface normals, ``(..., 3)``; normalised here (interpolated normals are not
        unit length).
    eye_position:
        Camera position, ``(3,)``.
    material:
        Material terms.
    lights:
        One light or a sequence of lights.
    tex_colour:
        Sampled texture RGB, broadcastable to ``(..., 3)`` (1 = untextured).

    Returns
    -------
    numpy.ndarray
        Linear RGB, ``(..., 3)``, not clamped.
    """
    lit, spec = shade_terms(points, normals, eye_position, material, lights)
    return lit * tex_colour + spec


# ------------------------------------------------------ Gouraud versus Phong


def triangle_barycentrics(n: int) -> np.ndarray:
    """Barycentric coordinates of a regular sample lattice on a triangle.

    Parameters
    ----------
    n:
        Subdivisions per edge (``n >= 1``); gives ``(n+1)(n+2)/2`` samples,
        including the three corners.

    Returns
    -------
    numpy.ndarray
        ``(S, 3)`` weights ``(w0, w1, w2)``, each row summing to 1.
    """
    if n < 1:
        raise ValueError(f"n = {n!r}: must be at least 1")
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    w1 = i[keep] / n
    w2 = j[keep] / n
    return np.stack([1.0 - w1 - w2, w1, w2], axis=-1)


def interpolate_barycentric(
    values: np.ndarray, faces: np.ndarray, face_ids: np.ndarray, barycentrics: np.ndarray
) -> np.ndarray:
    """Interpolate per-vertex values at sample points inside triangles.

    Parameters
    ----------
    values:
        Per-vertex data, ``(V, C)``.
    faces:
        Triangle vertex indices, ``(F, 3)`` (split quads into two triangles).
    face_ids:
        Triangle of each sample, ``(S,)``.
    barycentrics:
        Weights of the triangle's three vertices per sample, ``(S, 3)``.

    Returns
    -------
    numpy.ndarray
        ``(S, C)``.
    """
    values = np.asarray(values, float)
    corners = values[np.asarray(faces)[np.asarray(face_ids)]]  # (S, 3, C)
    return np.einsum("sk,skc->sc", np.asarray(barycentrics, float), corners)


def shade_gouraud(
    vertex_positions: np.ndarray,
    vertex_normals: np.ndarray,
    faces: np.ndarray,
    face_ids: np.ndarray,
    barycentrics: np.ndarray,
    eye_position: np.ndarray,
    material: PhongMaterial,
    lights: Light | Sequence[Light],
    tex_colour: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Gouraud shading: equation 6 at the vertices, colours interpolated inside faces.

    This is what the Blender Gouraud model does (a colour attribute computed per
    vertex, interpolated by the rasteriser). A highlight that falls between vertices
    is lost or smeared, which is the visible difference from :func:`shade_phong`.
    ``tex_colour`` is applied per sample after interpolation (the seed samples
    textures in the fragment shader in both models), so it may be ``(S, 3)``.

    Parameters
    ----------
    vertex_positions, vertex_normals:
        ``(V, 3)``.
    faces:
        ``(F, 3)`` triangle indices.
    face_ids, barycentrics:
        Samples: ``(S,)`` triangle ids and ``(S, 3)`` weights.
    eye_position, material, lights:
        As for :func:`shade`.
    tex_colour:
        Texture colour per sample, broadcastable to ``(S, 3)``.

    Returns
    -------
    numpy.ndarray
        ``(S, 3)`` RGB.
    """
    # Equation 6 is split so the texture multiplies the interpolated lit part only.
    lit_v, spec_v = shade_terms(vertex_positions, vertex_normals, eye_position, material, lights)
    lit = interpolate_barycentric(lit_v, faces, face_ids, barycentrics)
    spec = interpolate_barycentric(spec_v, faces, face_ids, barycentrics)
    return lit * tex_colour + spec


def shade_phong(
    vertex_positions: np.ndarray,
    vertex_normals: np.ndarray,
    faces: np.ndarray,
    face_ids: np.ndarray,
    barycentrics: np.ndarray,
    eye_position: np.ndarray,
    material: PhongMaterial,
    lights: Light | Sequence[Light],
    tex_colour: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Phong (per-pixel) shading: positions and normals interpolated, then equation 6.

    The interpolated normal is renormalised before shading (done in :func:`shade`),
    as a fragment shader does. Arguments as for :func:`shade_gouraud`.

    Returns
    -------
    numpy.ndarray
        ``(S, 3)`` RGB.
    """
    p = interpolate_barycentric(vertex_positions, faces, face_ids, barycentrics)
    n = interpolate_barycentric(vertex_normals, faces, face_ids, barycentrics)
    return shade(p, n, eye_position, material, lights, tex_colour)
