"""Contact transitions (issue 9, item 3): a surface with a gap, a wanted force to zero and back,
the cylinder's seam and the sphere's poles.

Bounds used below (measured in benchmarks/practice_contact.py, /work/notes/contact.md):

* contact lost time = the time the wanted path spends over the gap (computed from x_cd)
  within :data:`LOST_TOL` (the tool lags the path by a few ms; the force sensor's filter and
  delay do not matter: the metric reads the plant's force);
* re-contact peak ≤ 1.25 f_d + 1 N, the bound the shipped scenarios keep at first contact
  (tests/test_scenario.py): the tool meets the far edge at the depth it is at, so the peak is
  k_f times (the held depth + the servo's sag in the gap);
* the force back within 5 % of f_d over the last 10 % of the run.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from adcc.contact import ContactModel, contact_force
from adcc.controllers import CONTROLLERS
from adcc.exceptions import ConfigError
from adcc.metrics import wrap_difference
from adcc.planning.generator import MotionModificationGenerator
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.surfaces import Plane
from adcc.surfaces.stiffness import KP_SIZE, SurfaceRegions, stiffness_at, without_regions
from conftest import PLANAR2, apply_edits, designed_controllers, load_shipped, short_scenario

GAP = [{"from": 0.04, "to": 0.06}]
#: |contact_lost_time − time of the path over the gap| [s].
LOST_TOL = 0.03
F_D = 10.0


def run(data):
    return run_setup(build_setup(parse_scenario(data)))


def time_over_gap(record, lo: float, hi: float) -> float:
    """Time [s] the wanted path spends over the gap lo < x_cd1 < hi (planned loss)."""
    x = record.x_cd[:, 0]
    return float(np.count_nonzero((x > lo) & (x < hi)) * (record.t[1] - record.t[0]))


def assert_bounded(result) -> None:
    """Every recorded signal finite, the run plausible (joint speeds within the URDF's limits,
    torques within the ratings, no unplanned loss of contact)."""
    for name, value in result.record.arrays().items():
        assert np.isfinite(np.asarray(value, dtype=float)).all(), name
    assert result.status == "ok", (result.record.reason, result.implausible)


# ------------------------------------------------------------------------------ the kernels


def test_no_surface_in_a_gap_or_outside_the_extent():
    plane = Plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    regions = SurfaceRegions(1.0e4, GAP, {"from": [-0.1, -0.2], "to": [0.2, 0.2]})
    model = ContactModel(plane, regions)
    sp, kp = model.kernel_params()
    assert kp.shape == (KP_SIZE,) and model.regions is regions
    f, xc = np.empty(3), np.empty(2)
    for x, y, want in ((0.0, 0.0, 10.0), (0.05, 0.0, 0.0), (0.05, 0.19, 0.0), (0.3, 0.0, 0.0),
                       (0.0, 0.25, 0.0), (0.04, 0.0, 10.0), (0.06, 0.0, 10.0),
                       (0.2, 0.2, 10.0)):  # fmt: skip
        depth = contact_force(sp, kp, np.array([x, y, -1.0e-3]), f, xc)
        assert depth == pytest.approx(1.0e-3)  # the geometry goes on: only k_f is zero
        np.testing.assert_allclose(f, [0.0, 0.0, want], atol=1e-12, err_msg=f"{x}, {y}")
        assert regions.is_present([x, y]) == (want > 0.0)
    # the vectorized twin (the metrics' planned loss) is the kernel
    pts = np.random.default_rng(5).uniform([-0.2, -0.3], [0.3, 0.3], size=(400, 2))
    kernel = np.array([stiffness_at(kp, p) > 0.0 for p in pts])
    np.testing.assert_array_equal(regions.present_array(pts), kernel)
    assert 50 < np.count_nonzero(kernel) < 350
    # a band along x_c2 and a rectangle
    r2 = SurfaceRegions(1.0e3, [{"from": -0.01, "to": 0.01, "axis": 2},
                                {"from": [0.1, 0.1], "to": [0.2, 0.2]}])  # fmt: skip
    assert not r2.is_present([5.0, 0.0]) and r2.is_present([5.0, 0.02])
    assert not r2.is_present([0.15, 0.15]) and r2.is_present([0.15, 0.25])
    # the known-stiffness plan goes on through the gap
    plan = without_regions(kp)
    assert stiffness_at(plan, np.array([0.05, 0.0])) == 1.0e4
    assert stiffness_at(plan, np.array([0.3, 0.0])) == 1.0e4


@pytest.mark.parametrize(
    ("surface", "field"),
    [
        ({"gaps": [{"from": 0.06, "to": 0.04}]}, "surface.gaps.0.to"),
        ({"gaps": [{"from": 0.04}]}, "surface.gaps.0.to"),
        ({"gaps": [{"from": 0.0, "to": 0.1, "axis": 3}]}, "surface.gaps.0.axis"),
        ({"gaps": [{"from": "a", "to": 0.1}]}, "surface.gaps.0.from"),
        ({"gaps": [{"from": 0.0, "to": 0.01}] * 5}, "surface.gaps"),
        ({"extent": {"from": [0.0, 0.0], "to": [0.1]}}, "surface.extent"),
        ({"gaps": {"from": 0.0, "to": 0.1}}, "surface.gaps"),
    ],
)
def test_a_bad_region_names_its_field(surface, field):
    data = apply_edits(load_shipped(PLANAR2), {f"surface.{k}": v for k, v in surface.items()})
    with pytest.raises(ConfigError) as info:
        build_setup(parse_scenario(data))
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_the_generator_holds_after_a_loss_and_seeks_after_a_wanted_zero():
    """The no-contact rule (docs/derivation.md): held after a loss under a wanted force, within
    f_s / k̂_f of the last depth in contact; released by contact or by f_nd ≤ f_c; a generator
    that never touched (free space, a wanted zero force before) seeks the surface."""
    gen = MotionModificationGenerator("integral", lambda_f=0.0, gain=1.0e-4,
                                      stiffness_guess=1.0e4, search_force=1.0)  # fmt: skip
    gen.update_contact(F_D, 0.0)  # never in contact: seek
    assert not gen.holding and gen.hold(gen.compute_rate(F_D, 0.0)) > 0.0
    gen.depth = 1.0e-3
    gen.update_contact(F_D, F_D)  # in contact at δ_c = 1 mm
    gen.update_contact(F_D, 0.0)  # lost under a wanted force
    assert gen.holding
    rate = gen.compute_rate(F_D, 0.0)
    assert rate > 0.0 and gen.hold(rate) == rate  # may search f_s / k̂ = 0.1 mm deeper
    gen.depth = 1.0e-3 + 1.0e-4
    assert gen.hold(rate) == 0.0 and gen.hold(-rate) == -rate  # no deeper; may retract
    gen.update_contact(0.1, 0.0)  # no force wanted: the loss is planned
    assert not gen.holding
    gen.update_contact(F_D, 0.0)  # the force comes back without contact: seek
    assert not gen.holding
    frozen = MotionModificationGenerator("integral", lambda_f=0.0, gain=1.0e-4, search_force=0.0)
    frozen.depth = 1.0e-3
    frozen.update_contact(F_D, F_D)
    frozen.update_contact(F_D, 0.1)  # 0.1 N ≤ f_c = 0.2 N: no contact
    assert frozen.holding and frozen.hold(1.0) == 0.0
    with pytest.raises(ConfigError, match=r"controller\.generator\.search_force"):
        MotionModificationGenerator(search_force=-1.0)


# ------------------------------------------------------------------------------ runs


@pytest.fixture(scope="module")
def planar2_gap():
    return run(apply_edits(load_shipped(PLANAR2), {"surface.gaps": GAP}))


@pytest.fixture(scope="module")
def ur5_gap():
    """The shipped scenario (k_f unknown, rule on) and its twin with the rule off."""
    data = load_shipped("ur5-plane-gap")
    off = apply_edits(data, {"controller.generator.search_force": 1.0e9})
    return run(data), run(off)


def check_gap_run(result, lo=0.04, hi=0.06, f_d=F_D) -> None:
    rec, m = result.record, result.metrics
    assert_bounded(result)
    planned = time_over_gap(rec, lo, hi)
    assert planned > 0.3
    assert abs(m["contact_lost_time"] - planned) <= LOST_TOL, (m["contact_lost_time"], planned)
    assert m["contact_lost_unplanned_time"] <= LOST_TOL
    assert m["contact_losses"] == 1.0
    assert f_d < m["recontact_force_peak"] <= 1.25 * f_d + 1.0
    assert m["force_final_error"] <= 0.05 * f_d


def test_the_force_figure_shades_the_gap(planar2_gap):
    """The planned crossing of the gap is one interval, from the first to the last sample of
    x_cd over lo < x_cd1 < hi (the geometry, computed here), and the force figure shades it on
    both axes."""
    import adcc.plots as plots
    from adcc.metrics import intervals, planned_off_surface

    rec = planar2_gap.record
    x = rec.x_cd[:, 0]
    inside = np.flatnonzero((x > 0.04) & (x < 0.06))
    spans = intervals(rec.t, planned_off_surface(rec))
    assert spans == [(rec.t[inside[0]], rec.t[inside[-1]])]
    assert intervals(rec.t, np.zeros(rec.t.size, bool)) == []
    assert intervals(np.arange(5.0), np.array([1, 1, 0, 1, 0], bool)) == [(0.0, 1.0), (3.0, 3.0)]
    figures = plots.build_figures(planar2_gap)
    shaded = {name: [[(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches]
                     for ax in fig.axes] for name, fig in figures}  # fmt: skip
    for axis in shaded["force.png"]:
        assert len(axis) == 1
        np.testing.assert_allclose(axis[0], spans[0], atol=1e-12)


def test_planar2_loses_contact_over_the_gap_and_recovers(planar2_gap):
    check_gap_run(planar2_gap)
    rec = planar2_gap.record
    gap = (rec.x_c[:, 0] > 0.041) & (rec.x_c[:, 0] < 0.059)
    assert (rec.f_n[gap] == 0.0).all() and (rec.delta[gap] > 0.0).all()  # through the plane


def test_ur5_unknown_stiffness_recovers_and_the_generator_does_not_wind_up(ur5_gap):
    on, off = ur5_gap
    check_gap_run(on)
    gap = (on.record.x_cd[:, 0] > 0.04) & (on.record.x_cd[:, 0] < 0.06)
    depth_on = on.record.signals["generator.depth_d"]
    depth_off = off.record.signals["generator.depth_d"]
    before = depth_on[np.argmax(gap) - 1]  # the depth that gave f_d just before the gap
    k_hat = on.record.signals["generator.stiffness_estimate"][gap].max()
    # held: at most the force-lag's growth and f_s / k̂_f = 1 N / k̂_f deeper than before
    assert depth_on[gap].max() <= before + 0.5 * F_D / k_hat + 1.0 / k_hat
    assert depth_on[gap].max() < 0.1 * on.setup.reference.generator.max_depth
    # without the rule the depth runs on (the test can fail) and the re-contact is harder
    assert depth_off[gap].max() > 5.0 * depth_on[gap].max()
    assert off.metrics["recontact_force_peak"] > 3.0 * on.metrics["recontact_force_peak"]


def test_a_wanted_force_to_zero_and_back():
    """k_f unknown: the tool leaves the surface while f_nd = 0 (planned: not unplanned loss)
    and the generator seeks the surface again when the force comes back."""
    force = {"profile": "steps", "times": [0.0, 1.5, 3.0], "values": [F_D, 0.0, F_D],
             "smoothing": 0.2}  # fmt: skip
    gen = {"variant": "estimated_stiffness", "lambda_f": 1.0}
    data = apply_edits(load_shipped("planar2-line-unknown-stiffness"),
                       {"task.force": force, "task.duration": 5.0,
                        "controller.generator": gen})  # fmt: skip
    result = run(data)
    rec, m = result.record, result.metrics
    assert_bounded(result)
    zero = rec.f_nd == 0.0
    assert m["contact_lost_time"] > 0.5 and m["contact_losses"] == 1.0
    assert m["contact_lost_unplanned_time"] <= LOST_TOL
    assert (rec.f_n[zero] == 0.0).mean() > 0.5  # it did leave the surface
    assert m["recontact_force_peak"] <= 1.25 * F_D + 1.0
    assert m["force_final_error"] <= 0.05 * F_D


def _free_space_depth(setup, rec, k: int) -> float | None:
    """How much deeper than δ_d the law holds the tool where nothing pushes back (over a gap,
    at rest on the slow path), from its equation, the controller's gains and Pinocchio at q_k;
    exact model, no disturbance. None for the paper's servo family (no closed form).

    impedance, parallel, hybrid (S̄ = I without contact): Jᵀ(K e + f_cmd n_in) = 0, so
    x = x_d + f_cmd K⁻¹ n_in: f_cmd n_inᵀK⁻¹n_in deeper; computed torque: K_P e = M⁻¹Jᵀ f_nd
    n_out, f_nd n_inᵀJ K_P⁻¹M⁻¹Jᵀ n_in deeper; admittance: the held shift δ_a; a PD without
    gravity compensation: K_P e = g(q), n_outᵀ J K_P⁻¹ g deeper; PD + exact gravity: 0."""
    ctrl, name = setup.controller, setup.controller.name
    robot = ctrl.robot if hasattr(ctrl, "robot") else setup.robot
    model, data = robot.model, robot.model.createData()
    q = rec.q[k]
    pin.framesForwardKinematics(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, robot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
    n_out = np.asarray(setup.scenario.surface.normal, dtype=float)
    n_out /= np.linalg.norm(n_out)
    n6 = np.concatenate([-n_out, np.zeros(3)])
    if name in ("impedance", "parallel", "hybrid"):
        f_cmd = rec.f_nd[k] if name == "impedance" else rec.signals[f"{name}.force_command"][k]
        n_in = n6[list(ctrl.rows)]
        return float(f_cmd * n_in @ np.linalg.solve(ctrl.stiffness, n_in))
    if name == "computed_torque":
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        Jn = J[:3].T @ -n_out
        return float(rec.f_nd[k] * Jn @ (np.linalg.solve(M, Jn) / ctrl.kp))
    if name == "admittance":
        return float(rec.signals["admittance.shift"][k])
    if name == "pd":
        g = pin.computeGeneralizedGravity(model, data, q)
        return float(n_out @ J[:3] @ (g / ctrl.kp))
    if name in ("pd_gravity", "adaptive_position"):
        return 0.0
    return None


@pytest.mark.parametrize("controller", designed_controllers())
def test_every_controller_meets_the_far_edge_of_a_gap_as_its_law_says(controller):
    """2 s on planar2 at the shipped path speed over a 1 cm gap (exact model, no disturbance).
    Over the gap there is no force whoever pushes, so what tells controllers apart is the
    depth each law holds the tool at where nothing pushes back, and the re-contact that
    follows: the tool meets the far edge at that depth, so the re-contact peak is k_f times
    it. Each law's depth is computed here from its equation (:func:`_free_space_depth`) and
    must be met within 0.03 mm (the slow path's tracking lag: 0.012 mm at most measured), the
    peak within 0.3 N of k_f times it; the paper's servo family (no closed form: its integral
    and estimates still hold part of the contact force when the tool leaves) re-enters within
    25 % of δ_d."""
    edits = {"controller.type": controller, "surface.gaps": [{"from": 0.015, "to": 0.025}],
             "plant.disturbance": {"constant": 0.0, "position": 0.0, "velocity": 0.0}}  # fmt: skip
    if CONTROLLERS[controller].has("needs_model"):
        edits["controller.model"] = "exact"
    setup = build_setup(parse_scenario(short_scenario(PLANAR2, edits, 2.0)))
    result = run_setup(setup)
    rec, m = result.record, result.metrics
    assert rec.status == "ok", rec.reason
    inside = (rec.x_c[:, 0] > 0.015) & (rec.x_c[:, 0] < 0.025)  # the tool over the gap
    over = float(np.count_nonzero(inside) * (rec.t[1] - rec.t[0]))
    assert over > 0.1 and over - LOST_TOL <= m["contact_lost_time"] and m["contact_losses"] >= 1
    k = int(np.flatnonzero(inside)[-1])  # the last sample over the gap: the depth it re-enters at
    k_f = setup.scenario.surface.stiffness
    extra = _free_space_depth(setup, rec, k)
    if extra is None:
        assert abs(rec.delta[k] - rec.depth_d[k]) <= 0.25 * rec.depth_d[k]
        assert abs(m["recontact_force_peak"] - k_f * rec.depth_d[k]) <= 0.25 * rec.f_nd[k]
        return
    want = rec.depth_d[k] + extra
    assert rec.delta[k] == pytest.approx(want, abs=3e-5), (rec.delta[k], want)
    assert m["recontact_force_peak"] == pytest.approx(k_f * want, abs=0.3)


# ------------------------------------------------------------------------------ charts


def test_the_position_error_is_continuous_across_the_cylinder_seam():
    """UR5 pressing on a vertical cylinder whose seam θ = ±π faces the arm, the path crossing
    it: the raw coordinate jumps by 2πR, the metric does not."""
    R = 0.15
    data = apply_edits(load_shipped("ur5-plane-known-stiffness"), {
        "surface": {"shape": "cylinder", "point": [0.45 + R, 0.1, 0.4], "axis": [0, 0, 1],
                    "radius": R, "stiffness": 1.0e4},
        "task.path": {"profile": "line", "start": [math.pi * R - 0.04, 0.0],
                      "end": [math.pi * R + 0.04, 0.0]},
        "task.duration": 3.0,
    })  # fmt: skip
    result = run(data)
    rec = result.record
    assert_bounded(result)
    assert np.abs(rec.x_c[:, 0] - rec.x_cd[:, 0]).max() > math.pi * R  # it crossed the seam
    assert result.metrics["position_rms_error"] < 1.0e-3
    assert result.metrics["position_final_error"] < 1.0e-3
    assert result.record.info["chart_period"][0] == pytest.approx(2 * math.pi * R)


def test_wrap_difference_takes_the_period():
    d = np.array([[2 * math.pi - 0.01, 0.3], [-2 * math.pi + 0.02, -0.3], [0.5, 0.0]])
    np.testing.assert_allclose(wrap_difference(d, [2 * math.pi, 0.0]),
                               [[-0.01, 0.3], [0.02, -0.3], [0.5, 0.0]], atol=1e-12)  # fmt: skip


def test_a_path_near_a_sphere_pole_is_refused_with_the_reason():
    data = apply_edits(load_shipped("panda-sphere-known-stiffness"),
                       {"task.path": {"profile": "line", "start": [0.0, 0.0],
                                      "end": [0.0, 0.36]}})  # fmt: skip
    with pytest.raises(ConfigError) as info:
        build_setup(parse_scenario(data))
    assert info.value.field == "task.path"
    assert "pole" in str(info.value) and "78.5" in str(info.value)
    sphere = build_setup(parse_scenario(load_shipped("panda-sphere-known-stiffness"))).surface
    sphere.check_path(np.array([[0.0, 0.0], [0.0, 0.3]]))  # latitude 68.8°: allowed


def test_the_shipped_gap_scenario_reports_its_metrics(ur5_gap):
    """The contact metrics of the shipped gap run, recomputed here from the force series by
    their definitions (README): one loss, its length, and the largest force within 0.2 s after
    the tool touches again."""
    on, _ = ur5_gap
    rec, m = on.record, on.metrics
    t0 = rec.info.get("approach_time", 0.0)
    off = (rec.f_n <= 0.0) & (rec.t >= t0)
    dt = rec.t[1] - rec.t[0]
    assert m["contact_lost_time"] == pytest.approx(np.count_nonzero(off) * dt, abs=1.5 * dt)
    starts = np.flatnonzero(~off[:-1] & off[1:]) + 1  # contact → no contact
    ends = np.flatnonzero(off[:-1] & ~off[1:]) + 1  # no contact → contact: a re-contact
    assert m["contact_losses"] == starts.size == 1 and ends.size == 1
    window = (rec.t >= rec.t[ends[0]]) & (rec.t <= rec.t[ends[0]] + 0.2)
    assert m["recontact_force_peak"] == pytest.approx(rec.f_n[window].max(), rel=1e-9)
    assert 0.0 <= m["contact_lost_unplanned_time"] < 0.05 * m["contact_lost_time"]


def test_a_bounce_during_the_approach_is_a_counted_loss():
    """A stiff surface met at the approach's speed: the tool bounces off before the approach
    ends and is off the surface when the task starts. That is a loss (counted, with its
    re-contact peak), as the lost time already said, not a first touch."""
    from adcc.run import run_setup
    from adcc.scenario import build_setup, parse_scenario

    edits = {"task.approach": {"height": 0.02, "speed": 0.1}, "surface.stiffness": 1.0e5}
    data = short_scenario("ur5-plane-known-stiffness", edits, 0.6)
    result = run_setup(build_setup(parse_scenario(data)))
    rec, m = result.record, result.metrics
    start = rec.info["approach_time"]
    contact = (rec.delta > 0.0) & (rec.f_n > 0.0)
    assert contact[rec.t < start].any() and not contact[np.searchsorted(rec.t, start - 1e-9)]
    assert m["contact_lost_time"] > 0.05
    assert m["contact_losses"] == 1.0
    assert m["recontact_force_peak"] > 0.0
