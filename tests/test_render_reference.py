r"""The rasterizer against an analytic sphere: ray-sphere intersection with exact normals.

The reference evaluates the same reflection model with numpy and :func:`specshade.specular`
at the exact surface point under each pixel centre. The renderer draws a subdivided
icosahedron, so the two differ by the tessellation alone; the tolerance is derived from it.

Tolerance
---------
A triangle of the tessellation lies at most $h = r - d_f$ inside the sphere ($d_f$: the
distance of its plane from the centre). A ray meeting the sphere at incidence $\iota$ meets
the triangle at most $h / \cos\iota$ further on, which turns the radial direction, and so the
interpolated and renormalized normal (the vertex normals are radial), by at most
$\delta = h \tan\iota / (r - h)$. Pixels with $N \cdot V \ge 1/2$ ($\iota \le 60°$) are
compared, so $\delta \le \sqrt 3\, h / (r - h)$; the snapping of vertices to 1/256 pixel adds
$1/(256 R)$ for a sphere $R$ pixels in radius. The diffuse term moves by at most
$k_d E \delta$ per light; the lobe, as a function of the angle, moves by at most its largest
slope $\sigma$ (measured for the method) times the angle's change: $\delta$ for $N\cdot H$
(plus half the change of $V$), $2\delta$ for $R \cdot V$. The surface point moves by at most
$2h$, which turns $V$ and $L$ by $2h$ over their distances and changes a point light's
falloff by a relative $4h$ over its distance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from specshade import specular
from specshade.render import (
    Camera,
    Light,
    Material,
    Scene,
    energy_normalization,
    render,
    sphere_mesh,
)

SIZE = (160, 120)
CENTER = np.array([0.2, -0.1, 0.3])
RADIUS = 1.3
MATERIAL = Material(diffuse=(0.5, 0.35, 0.25), specular=(1.0, 0.95, 0.9), k_s=0.6)
AMBIENT = (0.02, 0.03, 0.04)
LIGHTS = (
    Light.directional((-0.4, 0.6, 0.7), color=(1.0, 1.0, 1.0), intensity=0.8),
    Light.point((3.0, 2.0, 4.0), color=(0.9, 0.8, 0.7), intensity=12.0),
)
CAMERA = Camera(eye=(0.6, 0.8, 5.5), target=tuple(CENTER), field_of_view=40.0)


def sphere_scene(subdivisions: int) -> Scene:
    return Scene(
        (sphere_mesh(subdivisions, CENTER, RADIUS, MATERIAL),),
        lights=LIGHTS,
        camera=CAMERA,
        ambient=AMBIENT,
        background=(0.0, 0.0, 0.0),
    )


def analytic_sphere(method, n, lobe="half-vector", normalize=False, k_s=MATERIAL.k_s, **options):
    """``(image, n_dot_v)``: the reflection model at the exact sphere under each pixel centre."""
    width, height = SIZE
    view = CAMERA.view_matrix()
    s_x, s_y = CAMERA.focal_lengths(width / height)
    x = ((np.arange(width) + 0.5) / width) * 2.0 - 1.0
    y = 1.0 - ((np.arange(height) + 0.5) / height) * 2.0
    xx, yy = np.meshgrid(x, y)
    direction_eye = np.stack([xx / s_x, yy / s_y, -np.ones_like(xx)], axis=-1)  # eye coordinates
    direction = direction_eye @ view[:3, :3]  # world coordinates (the inverse rotation)
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    origin = np.asarray(CAMERA.eye)
    offset = origin - CENTER
    b = direction @ offset
    c = offset @ offset - RADIUS**2
    discriminant = b * b - c
    hit = discriminant > 0.0
    distance = -b - np.sqrt(np.where(hit, discriminant, 0.0))
    point = origin + distance[..., None] * direction  # world coordinates
    normal = (point - CENTER) / RADIUS
    to_eye = -direction
    diffuse = np.asarray(MATERIAL.diffuse)
    specular_color = np.asarray(MATERIAL.specular) * k_s
    image = np.broadcast_to(np.asarray(AMBIENT) * diffuse, point.shape).copy()
    for light in LIGHTS:
        strength = np.multiply(light.color, light.intensity)
        if light.kind == "directional":
            to_light = np.broadcast_to(np.asarray(light.vector), point.shape)
            falloff = np.ones(point.shape[:-1])
        else:
            to_light = np.asarray(light.vector) - point
            squared = np.sum(to_light**2, axis=-1)
            to_light = to_light / np.sqrt(squared)[..., None]
            falloff = 1.0 / squared
        n_dot_l = np.sum(normal * to_light, axis=-1)
        if lobe == "half-vector":
            half = to_light + to_eye
            half /= np.linalg.norm(half, axis=-1, keepdims=True)
            t = np.sum(normal * half, axis=-1)
        else:
            mirror = 2.0 * n_dot_l[..., None] * normal - to_light
            t = np.sum(mirror * to_eye, axis=-1)
        highlight = specular(t, n, method, backend="numpy", **options)
        if normalize:
            highlight = highlight * energy_normalization(n, lobe) * n_dot_l
        lit = n_dot_l > 0.0
        term = diffuse * n_dot_l[..., None] + specular_color * highlight[..., None]
        image += np.where(lit[..., None], falloff[..., None] * strength * term, 0.0)
    image[~hit] = 0.0
    n_dot_v = np.where(hit, np.sum(normal * to_eye, axis=-1), -1.0)
    return image, n_dot_v


def lobe_slope(method, n, **options) -> float:
    """The largest slope of the method's lobe as a function of the angle, per radian."""
    angle = np.linspace(0.0, math.pi / 2.0, 200001)
    values = specular(np.cos(angle), n, method, backend="numpy", **options)
    return float(np.max(np.abs(np.diff(values)) / np.diff(angle)))


def tessellation_error_bound(scene: Scene, method, n, lobe, normalize, **options) -> float:
    """The bound of the module notes, for the scene's sphere and pixels with N.V >= 1/2."""
    mesh = scene.meshes[0]
    a, b, c = (mesh.positions[mesh.triangles[:, i]] for i in range(3))
    plane = np.cross(b - a, c - a)
    plane /= np.linalg.norm(plane, axis=1, keepdims=True)
    sagitta = float(np.max(RADIUS - np.abs(np.sum((a - CENTER) * plane, axis=1))))
    radius_pixels = (
        RADIUS
        / np.linalg.norm(np.subtract(CAMERA.eye, CENTER))
        * CAMERA.focal_lengths(SIZE[0] / SIZE[1])[1]
        * SIZE[1]
        / 2.0
    )
    normal_turn = math.sqrt(3.0) * sagitta / (RADIUS - sagitta) + 1.0 / (256.0 * radius_pixels)
    eye_distance = np.linalg.norm(np.subtract(CAMERA.eye, CENTER)) - RADIUS
    view_turn = 2.0 * sagitta / eye_distance
    slope = lobe_slope(method, n, **options)
    nu = energy_normalization(n, lobe) if normalize else 1.0
    bound = 0.0
    for light in LIGHTS:
        strength = float(np.max(np.multiply(light.color, light.intensity)))
        light_turn = 0.0
        falloff_change = 0.0
        if light.kind == "point":
            light_distance = np.linalg.norm(np.subtract(light.vector, CENTER)) - RADIUS
            strength /= light_distance**2
            light_turn = 2.0 * sagitta / light_distance
            falloff_change = 4.0 * sagitta / light_distance
        angle_change = (
            normal_turn + 0.5 * (view_turn + light_turn)
            if lobe == "half-vector"
            else 2.0 * normal_turn + view_turn + 2.0 * light_turn
        )
        specular_change = nu * (
            slope * angle_change + (normal_turn + light_turn if normalize else 0.0)
        )
        diffuse_change = normal_turn + light_turn
        bound += strength * (
            max(MATERIAL.diffuse) * diffuse_change
            + MATERIAL.k_s * max(MATERIAL.specular) * specular_change
            + falloff_change * (max(MATERIAL.diffuse) + MATERIAL.k_s * nu)
        )
    return bound + 1e-5  # float32 output


@pytest.mark.parametrize(
    "method, lobe, normalize",
    [
        ("exact", "half-vector", False),
        ("exact", "reflected", False),
        ("exact", "half-vector", True),
        ("exact", "reflected", True),
        ("pow2-schlick", "half-vector", False),
    ],
)
def test_sphere_matches_analytic_reference(method, lobe, normalize):
    n = 48.0
    scene = sphere_scene(5)
    result = render(scene, method, n, size=SIZE, cosine=lobe, normalize=normalize)
    reference, n_dot_v = analytic_sphere(method, n, lobe, normalize)
    interior = n_dot_v >= 0.5
    assert interior.sum() > 2000
    error = np.abs(result.linear.astype(np.float64) - reference)[interior]
    bound = tessellation_error_bound(scene, method, n, lobe, normalize)
    assert bound < 0.02 * reference.max(), f"the bound {bound} is too loose to mean anything"
    assert error.max() <= bound, f"max error {error.max():.5f} exceeds the bound {bound:.5f}"
    assert error.mean() <= 0.2 * bound
    # The highlight is there and in the right place.
    peak = np.unravel_index(np.argmax(reference.sum(axis=-1)), n_dot_v.shape)
    rendered_peak = np.unravel_index(np.argmax(result.linear.sum(axis=-1)), n_dot_v.shape)
    assert max(abs(peak[0] - rendered_peak[0]), abs(peak[1] - rendered_peak[1])) <= 1


def test_silhouette_matches_analytic_coverage():
    result = render(sphere_scene(5), "exact", 48.0, size=SIZE)
    _, n_dot_v = analytic_sphere("exact", 48.0)
    covered = result.linear.sum(axis=-1) > 0.0
    disagree = covered != (n_dot_v > -1.0)
    # Only pixels on the outline may differ: the polygon lies inside the sphere.
    assert disagree.sum() <= 0.02 * covered.sum()
    assert not np.any(disagree & (n_dot_v > 0.2))


def test_phong_shading_beats_gouraud_on_a_coarse_sphere():
    n = 64.0
    scene = sphere_scene(2)  # 320 triangles: the highlight spans only a few of them
    reference, n_dot_v = analytic_sphere("exact", n)
    phong = render(scene, "exact", n, size=SIZE, shading="phong").linear.astype(np.float64)
    gouraud = render(scene, "exact", n, size=SIZE, shading="gouraud").linear.astype(np.float64)
    flat = render(scene, "exact", n, size=SIZE, shading="flat").linear.astype(np.float64)
    interior = n_dot_v >= 0.5
    diffuse_only, _ = analytic_sphere("exact", n, k_s=0.0)
    specular_part = (reference - diffuse_only).max(axis=-1)
    highlight = interior & (specular_part > 0.1 * specular_part.max())
    assert highlight.sum() > 30, "the test needs a visible highlight"

    def rms(image, mask):
        return float(np.sqrt(np.mean((image - reference)[mask] ** 2)))

    assert rms(phong, highlight) < 0.25 * rms(gouraud, highlight)
    assert rms(phong, highlight) < 0.25 * rms(flat, highlight)
    assert rms(phong, interior) < min(rms(gouraud, interior), rms(flat, interior))
    # Phong shading keeps the highlight's peak; Gouraud shading loses part of it.
    peak = reference[highlight].max()
    assert abs(phong[highlight].max() - peak) < 0.02 * peak
    assert abs(gouraud[highlight].max() - peak) > 5 * abs(phong[highlight].max() - peak)
