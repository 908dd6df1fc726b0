"""The replay's scene (:mod:`adcc.replay`) and ``adcc view`` (no browser here: the pages are
opened in tests/test_pages_browser.py)."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from adcc.cli import main
from adcc.replay import ARROW_M_PER_N, FPS, compute_scene, replay_html
from adcc.run import run_scenario, write_results
from adcc.scenario import parse_scenario
from conftest import PLANAR2, load_shipped, short_scenario


def call(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def gap():
    """``ur5-plane-gap`` (10 s): UR5 meshes, contact lost over the gap and regained."""
    return run_scenario(parse_scenario(load_shipped("ur5-plane-gap")))


@pytest.fixture(scope="module")
def gap_scene(gap):
    s = gap.setup
    return compute_scene(s.robot, s.contact, gap.record, gap.status, s.scenario.name)


def test_frames_are_the_run_at_30_per_second_with_its_last_sample(gap, gap_scene):
    t = gap.record.t
    assert gap_scene.t[0] == t[0] and gap_scene.t[-1] == t[-1]
    steps = np.diff(gap_scene.t)
    assert np.all(steps > 0) and np.median(steps) == pytest.approx(1 / FPS, abs=1e-3)
    assert gap_scene.poses.shape == (gap_scene.t.size, len(gap_scene.paths), 12)


def test_the_tool_ball_is_where_the_engine_recorded_the_tool(gap, gap_scene):
    """The replay poses the arm from the joint angles (Pinocchio's kinematics); the engine
    recorded the tool position itself: the two agree to float32."""
    rec = gap.record
    k = gap_scene.paths.index(gap_scene.info["tool"])
    idx = np.searchsorted(rec.t, gap_scene.t)
    drawn = gap_scene.poses[:, k, 9:12]
    np.testing.assert_allclose(drawn, rec.position[idx], atol=2e-6)
    # the rotation block of every link is a rotation (column-major 3x3 in the first 9)
    for m in range(len(gap_scene.paths) - 2):
        rot = gap_scene.poses[:, m, :9].reshape(-1, 3, 3).transpose(0, 2, 1)
        np.testing.assert_allclose(rot @ rot.transpose(0, 2, 1), np.broadcast_to(np.eye(3),
                                   rot.shape), atol=1e-5)  # fmt: skip


def test_force_arrows_scale_with_the_wanted_and_the_measured_force(gap, gap_scene):
    rec = gap.record
    idx = np.searchsorted(rec.t, gap_scene.t)
    wanted = gap_scene.poses[:, gap_scene.paths.index("adcc/wanted"), 3:6]  # the arrow's y axis
    length = np.linalg.norm(wanted, axis=1)
    expect = np.clip(np.abs(rec.f_nd[idx]) * ARROW_M_PER_N, 1e-9, 0.4)
    np.testing.assert_allclose(length, expect, rtol=1e-5)
    measured = gap_scene.poses[:, gap_scene.paths.index("adcc/measured"), 3:6]
    sensed = rec.signal("sensor.f_n")[idx]
    expect = np.clip(np.abs(sensed) * ARROW_M_PER_N, 1e-9, 0.4)
    np.testing.assert_allclose(np.linalg.norm(measured, axis=1), expect, rtol=1e-5)
    # both point into the surface (the force the tool presses with), from the tool ball's edge
    into = -np.array([gap.setup.surface.compute_normal(p) for p in rec.position[idx]])
    for name in ("adcc/wanted", "adcc/measured"):
        pose = gap_scene.poses[:, gap_scene.paths.index(name)]
        axis = pose[:, 3:6] / np.linalg.norm(pose[:, 3:6], axis=1, keepdims=True)
        on = rec.f_nd[idx] > 0 if name == "adcc/wanted" else sensed > 0
        assert (np.einsum("ij,ij->i", axis[on], into[on]) > 0.999).all()
        middle = (
            rec.position[idx] + (0.015 + np.linalg.norm(pose[:, 3:6], axis=1)[:, None] / 2) * into
        )
        np.testing.assert_allclose(pose[on, 9:12], middle[on], atol=1e-6)
    # the readout says no contact over the gap, nor at the grazing start (f_n ~ 1e-13 N)
    contact = np.asarray(gap_scene.readout["contact"])
    assert contact.min() == 0 and contact.max() == 1
    assert rec.f_n[0] < 1e-9 and contact[0] == 0
    off, pressing = rec.f_n[idx] == 0.0, rec.f_n[idx] > 1.0  # over the gap; pressing
    assert off.sum() >= 25 and pressing.sum() >= 200  # the gap lasts about 1 s of 10
    assert (contact[off] == 0).all() and (contact[pressing] == 1).all()


def test_the_ur5_is_drawn_from_its_meshes_and_planar2_from_capsules(gap_scene):
    assert gap_scene.info["meshes"] == "visual meshes"
    assert sum(p.startswith("adcc/robot/link") for p in gap_scene.paths) == 7  # its 7 meshes
    res = run_scenario(parse_scenario(short_scenario(PLANAR2, duration=0.05)))
    scene = compute_scene(res.setup.robot, res.setup.contact, res.record, res.status, "p2")
    assert scene.info["meshes"] == "capsules"
    assert any(p.startswith("adcc/robot/joint") for p in scene.paths)


def test_the_page_is_self_contained_and_small(gap_scene):
    page = replay_html(gap_scene)
    assert len(page) < 5e6  # a 10 s UR5 run with its visual meshes (issue target)
    assert "http://" not in page.split("<script>")[0] and 'src="http' not in page
    assert page.count("<script") == 2  # the viewer and the player, both inline


def test_adcc_view_adds_the_replay_to_the_run_set(gap, tmp_path):
    out = tmp_path / "run"
    write_results(gap, out)
    before = json.loads((out / "metrics.json").read_text())
    assert "replay.html" not in before["files"]
    assert 'href="replay.html"' not in (out / "report.html").read_text()
    rc, _, stderr = call(["view", str(out)])
    assert rc == 0, stderr
    after = json.loads((out / "metrics.json").read_text())
    assert after["files"] == sorted([*before["files"], "replay.html"])
    assert {k: v for k, v in after.items() if k != "files"} == \
        {k: v for k, v in before.items() if k != "files"}  # fmt: skip
    assert (out / "replay.html").stat().st_size > 1e6
    assert 'href="replay.html"' in (out / "report.html").read_text()
    assert not list(tmp_path.glob(".run.adcc-*"))  # nothing left beside it
    # a later run without --replay takes the replay away with the old set
    write_results(gap, out)
    assert not (out / "replay.html").exists()


@pytest.mark.parametrize("make", ["missing", "empty", "not adcc"])
def test_adcc_view_of_a_folder_without_a_run_is_one_line_and_exit_2(tmp_path, make):
    target = tmp_path / "x"
    if make != "missing":
        target.mkdir()
    if make == "not adcc":
        (target / "metrics.json").write_text("{}")
    rc, _, stderr = call(["view", str(target)])
    assert rc == 2 and stderr.count("\n") == 1
    assert stderr.startswith("adcc: error: RUN_DIR: got ") and "Traceback" not in stderr


def _surface_mesh(scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices (V, 3), colours (V, 3), triangles (T, 3)) of the scene's surface command."""
    import umsgpack

    for cmd in scene.commands:
        c = umsgpack.unpackb(cmd)
        if c["path"] == "/adcc/surface":
            data = c["object"]["geometries"][0]["data"]
            arr = lambda d, t: np.frombuffer(d["array"].data, dtype=t)  # noqa: E731
            pos = arr(data["attributes"]["position"], np.float32).reshape(-1, 3)
            col = arr(data["attributes"]["color"], np.float32).reshape(-1, 3)
            tri = arr(data["index"], np.uint32).reshape(-1, 3)
            return pos, col, tri
    raise AssertionError("no surface in the scene")


def test_the_surface_has_its_gap_cut_out_and_its_patch_shaded(gap):
    """The surface is drawn from the contact law itself: no triangle over the gap (k_f = 0),
    the stiffer patch redder than the rest."""
    from adcc.scenario.plant import build_contact, build_robot

    data = load_shipped("ur5-plane-gap")
    rec = gap.record
    mid = gap.setup.surface.compute_coordinates(rec.position[0])
    data["surface"]["stiffness_patch"] = {"center": [float(mid[0]), float(mid[1])],
                                          "radius": 0.03, "stiffness": 1e5}  # fmt: skip
    scn = parse_scenario(data)
    robot = build_robot(scn.robot)
    contact = build_contact(scn, robot)
    scene = compute_scene(robot, contact, rec, "ok", "patched")
    pos, col, tri = _surface_mesh(scene)
    k = np.array([contact.stiffness_at(p) for p in pos])
    used = np.unique(tri)
    assert (k[used] > 0).all()  # no drawn vertex where there is no surface
    assert (k == 0).any()  # the gap is in the drawn region
    base = np.median(k[k > 0])
    patch, rest = k > 2 * base, np.isclose(k, base)
    assert patch.any() and rest.any()
    assert (col[patch, 0] > col[patch, 1]).all()  # redder in the stiffer patch
    assert (col[rest, 1] > col[rest, 0]).all()  # green elsewhere


def test_adcc_view_of_a_folder_without_a_files_list_keeps_its_set(gap, tmp_path):
    """A folder written by an adcc without metrics.json's list: its set is the contract's
    names present, all kept, and the next run still replaces it."""
    out = tmp_path / "run"
    write_results(gap, out)
    metrics = json.loads((out / "metrics.json").read_text())
    files = metrics.pop("files")
    (out / "force.png").unlink()  # a figure the user removed by hand
    (out / "metrics.json").write_text(json.dumps(metrics))
    rc, _, stderr = call(["view", str(out)])
    assert rc == 0, stderr
    after = json.loads((out / "metrics.json").read_text())
    assert after["files"] == sorted({*files, "replay.html"} - {"force.png"})
    assert {p.name for p in out.iterdir()} == set(after["files"])
    assert 'href="replay.html"' in (out / "report.html").read_text()
    write_results(gap, out)  # no clash with a file that looks like the user's
    assert not (out / "replay.html").exists()


def test_the_panda_on_its_sphere_is_drawn_from_its_meshes_where_it_ran():
    """Off the main job: the Panda's 11 visual meshes (fingers locked into the hand), a
    sphere's chart for the surface, and the tool ball where the engine recorded the tool."""
    data = short_scenario("panda-sphere-known-stiffness", duration=0.3)
    res = run_scenario(parse_scenario(data))
    s = res.setup
    scene = compute_scene(s.robot, s.contact, res.record, res.status, "panda")
    assert scene.info["meshes"] == "visual meshes"
    assert sum(p.startswith("adcc/robot/link") for p in scene.paths) == 11
    k = scene.paths.index(scene.info["tool"])
    idx = np.searchsorted(res.record.t, scene.t)
    np.testing.assert_allclose(scene.poses[:, k, 9:12], res.record.position[idx], atol=2e-6)
    pos, _, tri = _surface_mesh(scene)
    radius = np.linalg.norm(pos[np.unique(tri)] - np.asarray(s.surface.params()["center"]), axis=1)
    np.testing.assert_allclose(radius, s.surface.params()["radius"], rtol=1e-6)  # on the sphere
