"""Tests of the unilateral linear-spring contact model (eq. 2.4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcc._jit import jit
from adcc.contact import ContactModel, ContactState, contact_force
from adcc.exceptions import ConfigError
from adcc.surfaces import SURFACES, Cylinder, PatchStiffness, Plane, Sphere, make_surface
from adcc.surfaces.stiffness import KP_SIZE, constant_stiffness_params, stiffness_at

SURFACE_PARAMS = {
    "plane": {"point": [0.1, -0.2, 0.3], "normal": [0.3, -0.2, 1.0]},
    "sphere": {"center": [0.2, 0.1, -0.4], "radius": 0.35},
    "cylinder": {"point": [-0.1, 0.3, 0.2], "axis": [0.2, 1.0, -0.3], "radius": 0.25},
}
SHAPES = sorted(SURFACES)
K = 2.5e4  # [N/m]


def _points_at_depth(surf, depth, rng, n=10):
    """Points at a given depth, built by moving from a surface point along its normal."""
    out = []
    for _ in range(n):
        p0 = surf.compute_point(rng.uniform(-0.3, 0.3, size=2))
        out.append(p0 - depth * surf.compute_normal(p0))
    return out


def test_every_registered_shape_is_covered():
    assert set(SURFACE_PARAMS) == set(SURFACES)


def test_hand_computed_horizontal_plane():
    model = ContactModel(Plane([0.0, 0.0, 0.5], [0.0, 0.0, 1.0]), 1000.0)
    force, depth = model.compute_force(np.array([0.3, -0.2, 0.498]))
    assert depth == pytest.approx(0.002, abs=1e-15)
    np.testing.assert_allclose(force, [0.0, 0.0, 2.0], atol=1e-12)  # 1000 N/m · 2 mm, upwards
    force, depth = model.compute_force(np.array([0.3, -0.2, 0.51]))
    assert depth == pytest.approx(-0.01, abs=1e-15)
    np.testing.assert_array_equal(force, np.zeros(3))


def test_hand_computed_tilted_plane():
    # Outward normal (1, 0, 1)/√2, point 1 cm inside along the normal: |f| = 500·0.01 = 5 N.
    model = ContactModel(Plane([0.0, 0.0, 0.0], [1.0, 0.0, 1.0]), 500.0)
    s = 1.0 / math.sqrt(2.0)
    r = np.array([-0.01 * s, 0.7, -0.01 * s]) + 0.2 * np.array([s, 0.0, -s])
    force, depth = model.compute_force(r)
    assert depth == pytest.approx(0.01, abs=1e-14)
    np.testing.assert_allclose(force, [5.0 * s, 0.0, 5.0 * s], atol=1e-12)


def test_hand_computed_sphere():
    # Sphere R = 1 at the origin, point at distance 0.99 along (0, 0.6, 0.8).
    model = ContactModel(Sphere([0.0, 0.0, 0.0], 1.0), 100.0)
    force, depth = model.compute_force(0.99 * np.array([0.0, 0.6, 0.8]))
    assert depth == pytest.approx(0.01, abs=1e-14)
    np.testing.assert_allclose(force, [0.0, 0.6, 0.8], atol=1e-12)  # 100 · 0.01 = 1 N outwards


@pytest.mark.parametrize("shape", SHAPES)
def test_force_is_k_delta_n_out_inside_and_zero_outside(shape):
    surf = make_surface(shape, **SURFACE_PARAMS[shape])
    model = ContactModel(surf, K)
    rng = np.random.default_rng(11)
    for depth in (-0.05, -1e-4, 0.0, 1e-4, 0.003, 0.05):
        for r in _points_at_depth(surf, depth, rng):
            force, d = model.compute_force(r)
            assert force.shape == (3,)
            assert d == pytest.approx(depth, abs=1e-12)
            assert d == surf.compute_depth(r)
            if d > 0.0:
                np.testing.assert_allclose(force, K * d * surf.compute_normal(r), rtol=1e-12)
                # The surface pushes the tool out of the material: depth decreases along f.
                assert surf.compute_depth(r + 1e-6 * force / np.linalg.norm(force)) < d
            else:
                np.testing.assert_array_equal(force, np.zeros(3))


@pytest.mark.parametrize("shape", SHAPES)
def test_force_is_continuous_at_zero_depth(shape):
    surf = make_surface(shape, **SURFACE_PARAMS[shape])
    model = ContactModel(surf, K)
    p0 = surf.compute_point([0.05, -0.02])
    n = surf.compute_normal(p0)
    f0, d0 = model.compute_force(p0)
    assert d0 == pytest.approx(0.0, abs=1e-12)
    assert np.linalg.norm(f0) <= K * 1e-12
    for eps in (1e-3, 1e-6, 1e-9):
        f_in, _ = model.compute_force(p0 - eps * n)
        f_out, _ = model.compute_force(p0 + eps * n)
        assert np.linalg.norm(f_in - f0) == pytest.approx(K * eps, rel=1e-5, abs=K * 1e-12)
        assert np.linalg.norm(f_out - f0) <= K * 1e-12


@pytest.mark.parametrize("shape", SHAPES)
def test_stiffness_callable_is_evaluated_at_surface_coordinates(shape):
    surf = make_surface(shape, **SURFACE_PARAMS[shape])
    calls = []

    def k_of(x_c):
        calls.append(np.array(x_c))
        return 1000.0 + 4000.0 * (x_c[0] > 0.0)  # soft patch for x_c1 <= 0

    model = ContactModel(surf, k_of)
    d = 0.002
    for xc, k_expected in (([0.1, 0.05], 5000.0), ([-0.1, 0.05], 1000.0)):
        p0 = surf.compute_point(xc)
        r = p0 - d * surf.compute_normal(p0)
        calls.clear()
        force, depth = model.compute_force(r)
        assert depth == pytest.approx(d, abs=1e-12)
        assert np.linalg.norm(force) == pytest.approx(k_expected * d, rel=1e-9)
        assert calls, "stiffness callable not used"
        np.testing.assert_allclose(calls[-1], xc, atol=1e-12)
        assert model.stiffness_at(r) == k_expected
        state = model.compute_contact_state(r)
        np.testing.assert_allclose(state.force, force)


def test_constant_stiffness_at_any_point():
    model = ContactModel(Plane([0, 0, 0], [0, 0, 1]), 1234)
    assert model.stiffness_at(np.array([0.3, 0.2, 1.0])) == 1234.0


def test_contact_state_record():
    model = ContactModel(Plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), 1000.0)
    r = np.array([0.2, -0.1, -0.004])
    state = model.compute_contact_state(r)
    assert isinstance(state, ContactState)
    assert state.depth == pytest.approx(0.004)
    np.testing.assert_allclose(state.normal, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(state.force, [0.0, 0.0, 4.0])
    np.testing.assert_allclose(state.coordinates, [0.2, -0.1])
    with pytest.raises(AttributeError):
        state.depth = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        state.force[0] = 1.0
    outside = model.compute_contact_state(np.array([0.2, -0.1, 0.01]))
    assert outside.depth == pytest.approx(-0.01)
    np.testing.assert_array_equal(outside.force, np.zeros(3))
    np.testing.assert_allclose(outside.normal, [0.0, 0.0, 1.0])


@pytest.mark.parametrize("shape", SHAPES)
def test_returned_force_does_not_alias_internal_state(shape):
    surf = make_surface(shape, **SURFACE_PARAMS[shape])
    model = ContactModel(surf, K)
    p0 = surf.compute_point([0.0, 0.0])
    r = p0 - 0.001 * surf.compute_normal(p0)
    f1, _ = model.compute_force(r)
    expected = f1.copy()
    f1 *= -7.0
    f2, _ = model.compute_force(r)
    np.testing.assert_array_equal(f2, expected)
    r_out = p0 + 0.01 * surf.compute_normal(p0)
    f3, _ = model.compute_force(r_out)
    f3[:] = 5.0
    np.testing.assert_array_equal(model.compute_force(r_out)[0], np.zeros(3))
    # The surface's normal is unchanged by all this.
    np.testing.assert_allclose(model.compute_force(r)[0], expected)


@pytest.mark.parametrize("k", [0.0, -10.0, float("nan"), float("inf"), "stiff", None, True])
def test_invalid_stiffness_raises(k):
    with pytest.raises(ConfigError) as info:
        ContactModel(Plane([0, 0, 0], [0, 0, 1]), k)
    assert info.value.field == "contact.stiffness"


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan")])
def test_stiffness_callable_returning_invalid_value_raises(bad):
    model = ContactModel(Plane([0, 0, 0], [0, 0, 1]), lambda x_c: bad)
    with pytest.raises(ConfigError):
        model.compute_force(np.array([0.0, 0.0, -0.01]))


def test_surface_must_be_a_surface():
    with pytest.raises(ConfigError) as info:
        ContactModel("plane", 1000.0)  # type: ignore[arg-type]
    assert info.value.field == "contact.surface"


def test_bad_surface_arguments_raise_config_error():
    with pytest.raises(ConfigError) as info:
        Sphere([0, 0, 0], -0.2)
    assert info.value.field == "surface.radius"
    with pytest.raises(ConfigError) as info:
        Cylinder([0, 0, 0], [0, 1, 0], 0.0)
    assert info.value.field == "surface.radius"
    with pytest.raises(ConfigError) as info:
        Plane([0, 0, 0], [0, 0, 0])
    assert info.value.field == "surface.normal"
    with pytest.raises(ConfigError) as info:
        make_surface("cone", radius=1.0)
    assert info.value.field == "surface.shape"


# ---------------------------------------------------------------- compiled kernels


@jit
def _force_from_nopython(sp, kp, r):
    f = np.empty(3)
    xc = np.empty(2)
    depth = contact_force(sp, kp, r, f, xc)
    return depth, f, xc, stiffness_at(kp, xc)


def test_stiffness_parameter_vectors():
    kp = constant_stiffness_params(1234)
    np.testing.assert_array_equal(kp[:7], [0.0, 1234.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(kp[7:], 0.0)  # no gaps, no extent: surface everywhere
    assert kp.shape == (KP_SIZE,) == (33,)
    assert not kp.flags.writeable
    patch = PatchStiffness(2.0e4, [0.05, -0.02], radius=0.015, stiffness=3.0e3, blend=0.01)
    kp = patch.kernel_params()
    np.testing.assert_array_equal(kp[:7], [1.0, 2.0e4, 0.05, -0.02, 0.015, 3.0e3, 0.01])
    np.testing.assert_array_equal(kp[7:], 0.0)
    assert not kp.flags.writeable
    assert patch.kernel_params() is kp
    for bad in (0.0, -1.0, float("nan"), "stiff", True):
        with pytest.raises(ConfigError) as info:
            constant_stiffness_params(bad)
        assert info.value.field == "contact.stiffness"
    unknown = np.zeros(KP_SIZE)
    unknown[:2] = [5.0, 1.0]
    assert math.isnan(stiffness_at(unknown, np.zeros(2)))


def test_contract_a_patch_called_is_its_kernel_and_holds_its_two_stiffnesses():
    patch = PatchStiffness(2.0e4, [0.05, -0.02], radius=0.015, stiffness=3.0e3, blend=0.01)
    rng = np.random.default_rng(21)
    for _ in range(200):
        xc = np.array([0.05, -0.02]) + rng.uniform(-0.04, 0.04, size=2)
        assert patch(xc) == stiffness_at(patch.kernel_params(), xc)
        assert patch(list(xc)) == patch(xc)
    assert patch([0.05, -0.02]) == 3.0e3
    assert patch([0.5, 0.5]) == 2.0e4
    with pytest.raises(ValueError, match=r"\(2,\)"):
        patch([0.05])


@pytest.mark.parametrize("shape", SHAPES)
def test_contact_force_kernel_on_a_patch_is_k_delta_n(shape):
    surf = make_surface(shape, **SURFACE_PARAMS[shape])
    patch = PatchStiffness(2.0e4, [0.02, 0.01], radius=0.03, stiffness=3.0e3, blend=0.02)
    model = ContactModel(surf, patch)
    sp, kp = model.kernel_params()
    assert sp is surf.kernel_params()
    assert kp is patch.kernel_params()
    rng = np.random.default_rng(22)
    ks = set()
    for _ in range(60):
        xc = np.array([0.02, 0.01]) + rng.uniform(-0.07, 0.07, size=2)
        depth = float(rng.uniform(-0.005, 0.01))
        r = surf.compute_point(xc, depth)
        d, f, xc_k, k = _force_from_nopython(sp.copy(), kp.copy(), r)
        assert d == surf.compute_depth(r)
        np.testing.assert_array_equal(xc_k, surf.compute_coordinates(r))
        np.testing.assert_allclose(xc_k, xc, atol=1e-12)
        assert k == patch(xc_k)
        if d > 0.0:
            ks.add(k)
            np.testing.assert_allclose(f, k * d * surf.compute_normal(r), rtol=1e-12, atol=0)
        else:
            np.testing.assert_array_equal(f, np.zeros(3))
        # The model's methods are the kernel.
        force, depth_m = model.compute_force(r)
        assert depth_m == d
        np.testing.assert_array_equal(force, f)
        assert model.stiffness_at(r) == k
        state = model.compute_contact_state(r)
        np.testing.assert_array_equal(state.coordinates, xc_k)
        np.testing.assert_array_equal(state.force, f)
    assert 3.0e3 in ks and 2.0e4 in ks and len(ks) > 2  # inside, outside and in the ring


def test_constant_stiffness_kernel_params():
    surf = Plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    sp, kp = ContactModel(surf, 1500).kernel_params()
    assert sp is surf.kernel_params()
    np.testing.assert_array_equal(kp, constant_stiffness_params(1500.0))
    f = np.empty(3)
    xc = np.empty(2)
    depth = contact_force(sp, kp, np.array([0.3, -0.1, -0.002]), f, xc)
    assert depth == pytest.approx(0.002)
    np.testing.assert_allclose(f, [0.0, 0.0, 1500.0 * depth])
    np.testing.assert_allclose(xc, [0.3, -0.1])


def test_stiffness_callable_has_no_kernel_params():
    model = ContactModel(Plane([0, 0, 0], [0, 0, 1]), lambda x_c: 1.0e3)
    with pytest.raises(ConfigError) as info:
        model.kernel_params()
    assert info.value.field == "contact.stiffness"
