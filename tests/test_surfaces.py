"""Math-first tests of adcc.surfaces: implicit depth/normal, charts, frames, velocities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcc._jit import jit
from adcc.exceptions import ConfigError
from adcc.surfaces import SURFACES, Cylinder, Plane, Sphere, Surface, kernels, make_surface

# Per shape: constructor params (deliberately tilted / off-origin), an anchor and a length scale
# used to sample points near the surface, and the x_c box [m] in which the chart is regular.
EXAMPLES = {
    "plane": {
        "params": {"point": [0.1, -0.2, 0.3], "normal": [0.3, -0.2, 1.0]},
        "anchor": [0.1, -0.2, 0.3],
        "scale": 0.5,
        "xc_box": [(-1.0, 1.0), (-1.0, 1.0)],
    },
    "sphere": {
        "params": {"center": [0.2, 0.1, -0.4], "radius": 0.35},
        "anchor": [0.2, 0.1, -0.4],
        "scale": 0.35,
        "xc_box": [
            (-0.8 * math.pi * 0.35, 0.8 * math.pi * 0.35),
            (-0.4 * math.pi * 0.35, 0.4 * math.pi * 0.35),
        ],
    },
    "cylinder": {
        "params": {"point": [-0.1, 0.3, 0.2], "axis": [0.2, 1.0, -0.3], "radius": 0.25},
        "anchor": [-0.1, 0.3, 0.2],
        "scale": 0.25,
        "xc_box": [(-0.8 * math.pi * 0.25, 0.8 * math.pi * 0.25), (-0.5, 0.5)],
    },
}

SHAPES = sorted(SURFACES)
H = 1e-6  # finite-difference step [m]


def _surface(shape: str) -> Surface:
    return make_surface(shape, **EXAMPLES[shape]["params"])


def _near_points(shape: str, rng: np.random.Generator, n: int = 40) -> list[np.ndarray]:
    """Random points in a cube around the anchor with |δ| < 0.4·scale (chart-independent)."""
    surf = _surface(shape)
    anchor = np.asarray(EXAMPLES[shape]["anchor"])
    scale = EXAMPLES[shape]["scale"]
    pts: list[np.ndarray] = []
    while len(pts) < n:
        r = anchor + rng.uniform(-1.5 * scale, 1.5 * scale, size=3)
        if abs(surf.compute_depth(r)) < 0.4 * scale:
            pts.append(r)
    return pts


def _random_xc(shape: str, rng: np.random.Generator) -> np.ndarray:
    box = EXAMPLES[shape]["xc_box"]
    return np.array([rng.uniform(lo, hi) for lo, hi in box])


def _random_depth(shape: str, rng: np.random.Generator) -> float:
    return float(rng.uniform(-0.3, 0.3) * EXAMPLES[shape]["scale"])


def test_every_registered_shape_has_an_example():
    assert set(EXAMPLES) == set(SURFACES)
    for shape, cls in SURFACES.items():
        assert cls.name == shape
        assert isinstance(_surface(shape), cls)


# ---------------------------------------------------------------- implicit side


@pytest.mark.parametrize("shape", SHAPES)
def test_normal_is_minus_gradient_of_depth(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(1)
    for r in _near_points(shape, rng):
        grad = np.zeros(3)
        for i in range(3):
            e = np.zeros(3)
            e[i] = H
            grad[i] = (surf.compute_depth(r + e) - surf.compute_depth(r - e)) / (2 * H)
        n = surf.compute_normal(r)
        assert n.shape == (3,)
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
        # Distance-like depth: ‖∇δ‖ = 1, hence n_out = -∇δ exactly.
        np.testing.assert_allclose(n, -grad, atol=1e-6)


@pytest.mark.parametrize("shape", SHAPES)
def test_depth_and_normal_agree_with_separate_calls(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(2)
    for r in _near_points(shape, rng, 10):
        d, n = surf.compute_depth_and_normal(r)
        assert isinstance(d, float)
        assert d == pytest.approx(surf.compute_depth(r), abs=1e-15)
        np.testing.assert_allclose(n, surf.compute_normal(r), atol=1e-15)
        # Lists are accepted as well as arrays.
        assert surf.compute_depth(list(r)) == pytest.approx(d, abs=1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_depth_is_positive_inside_the_material(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(3)
    for r in _near_points(shape, rng, 10):
        n = surf.compute_normal(r)
        d = surf.compute_depth(r)
        # Moving against the outward normal goes deeper into the material, at unit rate.
        assert surf.compute_depth(r - 0.01 * n) == pytest.approx(d + 0.01, abs=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
def test_normal_returns_a_private_copy(shape):
    surf = _surface(shape)
    r = _near_points(shape, np.random.default_rng(4), 1)[0]
    n = surf.compute_normal(r)
    n0 = n.copy()
    n[:] = 0.0
    np.testing.assert_array_equal(surf.compute_normal(r), n0)


# ---------------------------------------------------------------- chart side


@pytest.mark.parametrize("shape", SHAPES)
def test_point_of_coordinates_and_depth_round_trip(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(5)
    for r in _near_points(shape, rng):
        xc = surf.compute_coordinates(r)
        assert xc.shape == (2,)
        np.testing.assert_allclose(surf.compute_point(xc, surf.compute_depth(r)), r, atol=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
def test_coordinates_and_depth_of_point_round_trip(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(6)
    for _ in range(40):
        xc = _random_xc(shape, rng)
        d = _random_depth(shape, rng)
        p = surf.compute_point(xc, d)
        assert p.shape == (3,)
        np.testing.assert_allclose(surf.compute_coordinates(p), xc, atol=1e-12)
        assert surf.compute_depth(p) == pytest.approx(d, abs=1e-12)
        # compute_point(x_c, δ) = surface point - δ·n_out.
        p0 = surf.compute_point(xc)
        assert surf.compute_depth(p0) == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(p, p0 - d * surf.compute_normal(p0), atol=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
def test_coordinates_are_invariant_along_the_normal(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(7)
    for r in _near_points(shape, rng, 20):
        n = surf.compute_normal(r)
        t = rng.uniform(-0.2, 0.2) * EXAMPLES[shape]["scale"]
        np.testing.assert_allclose(
            surf.compute_coordinates(r + t * n), surf.compute_coordinates(r), atol=1e-12
        )


@pytest.mark.parametrize("shape", SHAPES)
def test_frame_is_orthonormal_right_handed_and_tangent(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(8)
    for _ in range(30):
        xc = _random_xc(shape, rng)
        frame = surf.compute_frame(xc)
        assert frame.shape == (3, 3)
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0, abs=1e-12)
        t1, t2, n = frame.T
        np.testing.assert_allclose(np.cross(n, t1), t2, atol=1e-12)
        assert abs(t2 @ n) < 1e-12
        p = surf.compute_point(xc)
        np.testing.assert_allclose(n, surf.compute_normal(p), atol=1e-12)
        e = np.array([H, 0.0])
        dp1 = (surf.compute_point(xc + e) - surf.compute_point(xc - e)) / (2 * H)
        np.testing.assert_allclose(t1, dp1 / np.linalg.norm(dp1), atol=1e-6)
        # t2 spans, with t1, the tangent plane: ∂p/∂x_c2 has no normal component.
        e = np.array([0.0, H])
        dp2 = (surf.compute_point(xc + e) - surf.compute_point(xc - e)) / (2 * H)
        assert abs(dp2 @ n) < 1e-6


@pytest.mark.parametrize("shape", SHAPES)
def test_point_velocity_is_the_derivative_of_compute_point(shape):
    surf = _surface(shape)
    rng = np.random.default_rng(9)
    for _ in range(30):
        xc = _random_xc(shape, rng)
        d = _random_depth(shape, rng)
        xc_dot = rng.normal(size=2)
        d_dot = float(rng.normal())
        v = surf.compute_point_velocity(xc, xc_dot, d, d_dot)
        assert v.shape == (3,)
        fd = (
            surf.compute_point(xc + H * xc_dot, d + H * d_dot)
            - surf.compute_point(xc - H * xc_dot, d - H * d_dot)
        ) / (2 * H)
        np.testing.assert_allclose(v, fd, atol=1e-6)


@pytest.mark.parametrize("shape", SHAPES)
def test_params_rebuild_the_same_surface(shape):
    surf = _surface(shape)
    clone = make_surface(surf.name, **surf.params())
    assert type(clone) is type(surf)
    assert clone.params().keys() == surf.params().keys()
    for key, value in surf.params().items():
        assert clone.params()[key] == pytest.approx(value, abs=1e-15)
    for r in _near_points(shape, np.random.default_rng(10), 5):
        assert clone.compute_depth(r) == pytest.approx(surf.compute_depth(r), abs=1e-14)
        np.testing.assert_allclose(
            clone.compute_coordinates(r), surf.compute_coordinates(r), atol=1e-14
        )
    assert repr(surf).startswith(type(surf).__name__ + "(")


# ---------------------------------------------------------------- coordinate contracts


def test_plane_with_normal_z_has_exact_cartesian_coordinates():
    p = np.array([0.4, -0.3, 0.25])
    plane = Plane(p, [0.0, 0.0, 2.0])
    np.testing.assert_array_equal(plane.normal, [0.0, 0.0, 1.0])
    for a, b, d in [(0.1, 0.2, 0.003), (-0.5, 0.7, -0.02), (0.0, 0.0, 0.0)]:
        r = p + np.array([a, b, -d])
        np.testing.assert_allclose(plane.compute_coordinates(r), [a, b], atol=1e-15)
        assert plane.compute_depth(r) == pytest.approx(d, abs=1e-15)
    np.testing.assert_array_equal(plane.compute_frame([0.3, 0.1]), np.eye(3))


def test_plane_with_normal_x_uses_world_y():
    plane = Plane([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(plane.compute_frame([0.0, 0.0]), [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(plane.compute_coordinates([-0.01, 0.2, 0.3]), [0.2, 0.3])
    assert plane.compute_depth([-0.01, 0.2, 0.3]) == pytest.approx(0.01)
    # Threshold |n·x| > 0.9: just above uses world y, just below world x.
    above = Plane([0, 0, 0], [0.91, 0.0, math.sqrt(1 - 0.91**2)])
    below = Plane([0, 0, 0], [0.89, 0.0, math.sqrt(1 - 0.89**2)])
    assert above.compute_frame([0, 0])[:, 0] == pytest.approx([0.0, 1.0, 0.0])
    assert below.compute_frame([0, 0])[1, 0] == pytest.approx(0.0)
    assert below.compute_frame([0, 0])[0, 0] > 0.0


def test_tilted_plane_in_xz_keeps_t1_in_xz_plane():
    n = np.array([-0.5, 0.0, 1.0]) / math.hypot(0.5, 1.0)
    plane = Plane([0.0, 0.0, 0.0], n)
    t1 = plane.compute_frame([0.0, 0.0])[:, 0]
    expected = np.array([1.0, 0.0, 0.5]) / math.hypot(1.0, 0.5)  # x projected on the plane
    np.testing.assert_allclose(t1, expected, atol=1e-15)
    # Moving along t1 by s changes only the first coordinate, by s.
    np.testing.assert_allclose(plane.compute_coordinates(0.3 * t1), [0.3, 0.0], atol=1e-15)


def test_sphere_coordinates_are_arc_lengths_from_the_top():
    c = np.array([0.1, 0.2, -0.3])
    R = 0.5
    sphere = Sphere(c, R)
    np.testing.assert_allclose(
        sphere.compute_coordinates(c + np.array([0.0, 0.0, R])), [0.0, 0.0], atol=1e-15
    )
    np.testing.assert_allclose(sphere.compute_frame([0.0, 0.0]), np.eye(3), atol=1e-15)
    for ang in (-2.0, -0.4, 0.3, 1.5, 2.9):
        # Great circle in the x–z plane, from +z towards +x; radius changes leave x_c alone.
        r = c + 0.8 * R * np.array([math.sin(ang), 0.0, math.cos(ang)])
        np.testing.assert_allclose(sphere.compute_coordinates(r), [R * ang, 0.0], atol=1e-14)
        # Meridian in the y–z plane, from +z towards +y.
        if abs(ang) < math.pi / 2:
            r = c + 1.2 * R * np.array([0.0, math.sin(ang), math.cos(ang)])
            np.testing.assert_allclose(sphere.compute_coordinates(r), [0.0, R * ang], atol=1e-14)
    # Inverse uses direction (cos b sin a, sin b, cos b cos a).
    a, b = 0.7, -0.4
    d = np.array([math.cos(b) * math.sin(a), math.sin(b), math.cos(b) * math.cos(a)])
    np.testing.assert_allclose(sphere.compute_point([R * a, R * b], 0.1), c + (R - 0.1) * d)


def test_sphere_depth_and_normal_closed_form():
    sphere = Sphere([0.0, 0.0, 0.0], 2.0)
    d, n = sphere.compute_depth_and_normal(np.array([0.0, 3.0, 4.0]))
    assert d == pytest.approx(-3.0)
    np.testing.assert_allclose(n, [0.0, 0.6, 0.8])
    # Centre: normal undefined, a finite unit vector is returned, depth is R.
    d, n = sphere.compute_depth_and_normal(np.zeros(3))
    assert d == 2.0
    assert np.linalg.norm(n) == pytest.approx(1.0)


def test_cylinder_along_y_uses_arc_in_xz_plane_like_the_sphere():
    c = np.array([0.2, -0.1, -0.5])
    R = 0.4
    cyl = Cylinder(c, [0.0, 2.0, 0.0], R)
    sphere = Sphere(c, R)
    np.testing.assert_allclose(cyl.compute_frame([0.0, 0.0]), np.eye(3), atol=1e-15)
    for ang in (-2.5, -1.0, 0.0, 0.6, 2.0):
        u = np.array([math.sin(ang), 0.0, math.cos(ang)])
        r = c + 0.9 * R * u + np.array([0.0, 0.3, 0.0])
        np.testing.assert_allclose(cyl.compute_coordinates(r), [R * ang, 0.3], atol=1e-14)
        assert cyl.compute_depth(r) == pytest.approx(0.1 * R)
        np.testing.assert_allclose(cyl.compute_normal(r), u, atol=1e-15)
        r0 = c + 0.9 * R * u
        assert sphere.compute_coordinates(r0)[0] == pytest.approx(cyl.compute_coordinates(r0)[0])


def test_cylinder_reference_direction_falls_back_to_world_x():
    cyl = Cylinder([0.0, 0.0, 0.0], [0.0, 0.3, 1.0], 1.0)  # |axis·z| > 0.9
    e1 = cyl.compute_normal([1.0, 0.0, 0.0])
    np.testing.assert_allclose(e1, [1.0, 0.0, 0.0], atol=1e-15)
    assert cyl.compute_coordinates([1.0, 0.0, 0.0])[0] == pytest.approx(0.0, abs=1e-15)


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("shape", "params", "field"),
    [
        ("sphere", {"center": [0, 0, 0], "radius": 0.0}, "surface.radius"),
        ("sphere", {"center": [0, 0, 0], "radius": -1.0}, "surface.radius"),
        ("sphere", {"center": [0, 0, 0], "radius": float("nan")}, "surface.radius"),
        ("sphere", {"center": [0, 0, 0], "radius": float("inf")}, "surface.radius"),
        ("sphere", {"center": [0, 0, 0], "radius": "big"}, "surface.radius"),
        ("sphere", {"center": [0, 0], "radius": 1.0}, "surface.center"),
        ("sphere", {"center": [0, float("nan"), 0], "radius": 1.0}, "surface.center"),
        ("plane", {"point": [0, 0, 0], "normal": [0, 0, 0]}, "surface.normal"),
        ("plane", {"point": [0, 0, 0], "normal": [0, 0, float("inf")]}, "surface.normal"),
        ("plane", {"point": [[0, 0, 0]], "normal": [0, 0, 1]}, "surface.point"),
        ("plane", {"point": "origin", "normal": [0, 0, 1]}, "surface.point"),
        ("cylinder", {"point": [0, 0, 0], "axis": [0, 0, 0], "radius": 1.0}, "surface.axis"),
        ("cylinder", {"point": [0, 0, 0], "axis": [0, 1, 0], "radius": -0.1}, "surface.radius"),
        ("cylinder", {"point": [0, 0, 0, 0], "axis": [0, 1, 0], "radius": 1.0}, "surface.point"),
        ("plane", {"point": [0, 0, 0]}, "surface.normal"),
        ("sphere", {"center": [0, 0, 0], "radius": 1.0, "colour": "red"}, "surface.colour"),
    ],
)
def test_invalid_parameters_raise_config_error(shape, params, field):
    with pytest.raises(ConfigError) as info:
        make_surface(shape, **params)
    assert info.value.field == field


def test_unknown_shape_raises_config_error():
    with pytest.raises(ConfigError) as info:
        make_surface("torus", radius=1.0)
    assert info.value.field == "surface.shape"
    assert "plane" in info.value.expected


def test_direct_constructors_validate():
    with pytest.raises(ConfigError):
        Sphere([0, 0, 0], 0)
    with pytest.raises(ConfigError):
        Plane([0, 0, 0], [1e-15, 0, 0])
    with pytest.raises(ConfigError):
        Cylinder([0, 0, 0], [0, 1, 0], True)


# ---------------------------------------------------------------- compiled kernels


@jit
def _call_every_kernel(sp, r, xc, xc_dot, depth, depth_dot, points):
    """Calls each surface kernel from nopython code; returns all outputs in one flat array."""
    n = np.empty(3)
    xc_r = np.empty(2)
    p = np.empty(3)
    nc = np.empty(3)
    dp = np.empty((3, 2))
    dn = np.empty((3, 2))
    q = np.empty(3)
    R = np.empty((3, 3))
    v = np.empty(3)
    xcs = np.empty((points.shape[0], 2))
    d = kernels.surface_depth_normal(sp, r, n)
    kernels.surface_coordinates(sp, r, xc_r)
    kernels.surface_chart(sp, xc, p, nc, dp, dn)
    kernels.surface_point(sp, xc, depth, q)
    kernels.surface_frame(sp, xc, R)
    kernels.surface_point_velocity(sp, xc, xc_dot, depth, depth_dot, v)
    kernels.coordinates_array(sp, points, xcs)
    return np.concatenate(
        (np.array([d]), n, xc_r, p, nc, dp.ravel(), dn.ravel(), q, R.ravel(), v, xcs.ravel())
    )


@pytest.mark.parametrize("shape", SHAPES)
def test_kernel_params_layout(shape):
    surf = _surface(shape)
    sp = surf.kernel_params()
    assert sp.shape == (kernels.SP_SIZE,) == (16,)
    assert sp.dtype == np.float64
    assert not sp.flags.writeable
    assert surf.kernel_params() is sp  # cached
    if shape == "plane":
        assert sp[0] == kernels.PLANE == 0
        parts = (surf.point, surf.normal, surf.t1, surf.t2)
        np.testing.assert_array_equal(sp[1:13], np.concatenate(parts))
        np.testing.assert_array_equal(sp[13:], 0.0)
    elif shape == "sphere":
        assert sp[0] == kernels.SPHERE == 1
        np.testing.assert_array_equal(sp[1:4], surf.center)
        assert sp[4] == surf.radius
        np.testing.assert_array_equal(sp[5:], 0.0)
    else:
        assert sp[0] == kernels.CYLINDER == 2
        parts = (surf.point, surf.axis, surf.e1, surf.e2)
        np.testing.assert_array_equal(sp[1:13], np.concatenate(parts))
        assert sp[13] == surf.radius
        np.testing.assert_array_equal(sp[14:], 0.0)


@pytest.mark.parametrize("shape", SHAPES)
def test_contract_the_kernels_run_from_nopython_code_as_the_methods_call_them(shape):
    """A contract (the methods wrap these kernels): the compiled loop can call each of them;
    the geometry itself is checked against closed forms by the other tests here."""
    surf = _surface(shape)
    rng = np.random.default_rng(12)
    points = np.array(_near_points(shape, rng, 7))
    for r in points:
        xc = _random_xc(shape, rng)
        xc_dot = rng.normal(size=2)
        d = _random_depth(shape, rng)
        d_dot = float(rng.normal())
        # A writable copy of the parameters, as the compiled loop holds them.
        out = _call_every_kernel(surf.kernel_params().copy(), r, xc, xc_dot, d, d_dot, points)
        p, n, dp, dn = surf._evaluate_chart(xc)
        expected = np.concatenate(
            (
                [surf.compute_depth(r)],
                surf.compute_normal(r),
                surf.compute_coordinates(r),
                p, n, dp.ravel(), dn.ravel(),
                surf.compute_point(xc, d),
                surf.compute_frame(xc).ravel(),
                surf.compute_point_velocity(xc, xc_dot, d, d_dot),
                surf.compute_coordinates_array(points).ravel(),
            )
        )  # fmt: skip
        np.testing.assert_array_equal(out, expected)


@pytest.mark.parametrize("shape", SHAPES)
def test_coordinates_array_agrees_with_per_point_calls(shape):
    surf = _surface(shape)
    pts = np.array(_near_points(shape, np.random.default_rng(13), 50))
    xcs = surf.compute_coordinates_array(pts)
    assert xcs.shape == (50, 2)
    for r, xc in zip(pts, xcs, strict=True):
        np.testing.assert_array_equal(xc, surf.compute_coordinates(r))
    out = np.full((50, 2), np.nan)
    kernels.coordinates_array(surf.kernel_params(), pts, out)
    np.testing.assert_array_equal(out, xcs)
    # Lists, non-contiguous views and empty inputs.
    np.testing.assert_array_equal(surf.compute_coordinates_array(pts.tolist()), xcs)
    wide = np.zeros((50, 6))
    wide[:, ::2] = pts
    np.testing.assert_array_equal(surf.compute_coordinates_array(wide[:, ::2]), xcs)
    np.testing.assert_array_equal(surf.compute_coordinates(wide[0, ::2]), xcs[0])
    assert surf.compute_coordinates_array(np.zeros((0, 3))).shape == (0, 2)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        surf.compute_coordinates_array(pts[:, :2])


@pytest.mark.parametrize("shape", SHAPES)
def test_methods_refuse_wrong_shapes(shape):
    surf = _surface(shape)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        surf.compute_depth([0.0, 0.0])
    with pytest.raises(ValueError, match=r"\(2,\)"):
        surf.compute_point([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"\(2,\)"):
        surf.compute_frame([0.0])


def test_singular_points_give_the_documented_values():
    sphere = Sphere([0.1, 0.2, 0.3], 0.5)
    d, n = sphere.compute_depth_and_normal(np.array([0.1, 0.2, 0.3]))
    assert d == 0.5
    np.testing.assert_array_equal(n, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(sphere.compute_coordinates([0.1, 0.2, 0.3]), [0.0, 0.0])
    cyl = Cylinder([0.1, 0.2, 0.3], [0.0, 1.0, 0.0], 0.4)
    on_axis = np.array([0.1, 0.7, 0.3])
    d, n = cyl.compute_depth_and_normal(on_axis)
    assert d == 0.4
    np.testing.assert_array_equal(n, cyl.e1)
    np.testing.assert_allclose(cyl.compute_coordinates(on_axis), [0.0, 0.5], atol=1e-15)


def test_unknown_shape_id_gives_nan():
    sp = np.zeros(16)
    sp[0] = 7.0
    n = np.zeros(3)
    xc = np.zeros(2)
    R = np.zeros((3, 3))
    assert math.isnan(kernels.surface_depth_normal(sp, np.zeros(3), n))
    kernels.surface_coordinates(sp, np.zeros(3), xc)
    kernels.surface_frame(sp, np.zeros(2), R)
    assert np.isnan(n).all() and np.isnan(xc).all() and np.isnan(R).all()
