"""A controller of a user's own, defined in this file alone with the public API
(:mod:`adcc.extend`), with gain names, a signal, a metric and a figure of its own, run from a
YAML scenario through ``adcc run`` and ``adcc compare`` with no adcc file edited (issue 21,
item 2): registered by the decorator, named by its import path, and declared as an installed
package's entry point."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import sys
import textwrap
from typing import ClassVar

import numpy as np
import pytest
from pydantic import Field

from adcc.cli import main
from adcc.extend import (
    CONTROL_OUTPUT,
    CONTROLLERS,
    PER_JOINT,
    PLANS_CONTACT,
    Controller,
    ControllerSpec,
    DesignGains,
    Figure,
    Positive,
    kernel,
    obs_q,
    obs_qdot,
    ref_q_d,
    ref_qdot_d,
)
from adcc.scenario import load_yaml
from conftest import short_scenario, write_yaml


# -- the user's controller: a joint PD that clips at a share of each drive's rating ----------
@kernel(CONTROL_OUTPUT)
def clipped_pd_output(p, s, obs, ref, tau, sig):
    """τ_i = clip(−K_i (q_i − q_d,i) − D_i (q̇_i − q̇_d,i), ±τ̄_i); sig[0] = 1 if one clipped."""
    n = int(p[0])
    clipped = 0.0
    for i in range(n):
        u = -p[1 + i] * (obs[obs_q(n) + i] - ref[ref_q_d(n) + i])
        u -= p[1 + n + i] * (obs[obs_qdot(n) + i] - ref[ref_qdot_d(n) + i])
        limit = p[1 + 2 * n + i]
        if u > limit or u < -limit:
            clipped = 1.0
            u = limit if u > 0.0 else -limit
        tau[i] = u
    sig[0] = clipped
    return 0


class ClippedPDGains(DesignGains):
    """``controller.gains`` of the clipped PD: names of its own."""

    spring: Positive = 300.0  #: K [N·m/rad], every joint
    damper: Positive = 30.0  #: D [N·m·s/rad], every joint
    torque_share: float = Field(0.8, gt=0.0, le=1.0)  #: τ̄_i / τ_r,i [-]


class ClippedPDSpec(ControllerSpec):
    """``controller`` of the clipped PD."""

    gains: ClippedPDGains = ClippedPDGains()


class ClippedPD(Controller):
    """The user's controller: a joint PD clipped at a share of the drives' rated torque."""

    name = "clipped_pd"
    namespace = "clipped"
    tags = frozenset({PLANS_CONTACT, PER_JOINT})
    Spec = ClippedPDSpec
    output_kernel = clipped_pd_output
    signal_units: ClassVar[dict[str, str]] = {"clipped": "-"}

    @classmethod
    def from_design(cls, design, spec=None):
        g = (spec or ClippedPDSpec()).gains
        return cls(g.spring, g.damper, g.torque_share * design.rated_torque)

    def __init__(self, spring, damper, limit):
        self.spring, self.damper = float(spring), float(damper)
        self.limit = np.asarray(limit, dtype=float)
        super().__init__(self.limit.size)

    def compute_params(self):
        n = self.n
        return np.concatenate([[n], np.full(n, self.spring), np.full(n, self.damper), self.limit])

    def signal_shapes(self):
        return {"clipped": ()}

    def compute_metrics(self, record):
        clipped = record.signal(f"{self.namespace}.clipped")
        dt = float(record.t[1] - record.t[0]) if record.t.size > 1 else 0.0
        return {f"{self.namespace}.clipped_time": float(np.count_nonzero(clipped) * dt)}

    def compute_figures(self, record, metrics):
        def draw(plt):
            fig, ax = plt.subplots(figsize=(6, 3))
            ax.step(record.t, record.signal(f"{self.namespace}.clipped"))
            ax.set_xlabel("time [s]")
            return fig

        return [Figure("clipped.png", draw)]


MODULE = __name__  # this file, importable by its name (tests/ is on sys.path)
GAINS = {"spring": 200.0, "damper": 25.0, "torque_share": 0.5}


@pytest.fixture
def registry_snapshot():
    """The controllers registered after the test are removed (the registry-wide tests and
    comparisons elsewhere see only adcc's own)."""
    before = set(CONTROLLERS)
    yield
    for name in set(CONTROLLERS) - before:
        del CONTROLLERS[name]


def call(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _scenario(tmp_path, kind):
    data = short_scenario(edits={"controller": {"type": kind, "gains": GAINS}}, duration=0.4)
    return write_yaml(tmp_path / "mine.yaml", data)


def _check_run(out, kind):
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == kind or metrics["controller"] == "clipped_pd"
    assert "clipped.clipped_time" in metrics
    assert (out / "clipped.png").stat().st_size > 1000
    ts = np.load(out / "timeseries.npz")
    # the law as written above, from the record: τ = clip(−K e − D ė, ±0.5 τ_r)
    scn = load_yaml((out / "scenario.yaml").read_text())
    assert scn["controller"]["gains"]["spring"] == GAINS["spring"]  # its own gains, as used
    rated = np.asarray(scn["controller"]["gains"]["rated_torque"], float)
    u = -GAINS["spring"] * (ts["q"] - ts["q_d"]) - GAINS["damper"] * (ts["qdot"] - ts["qdot_d"])
    limit = GAINS["torque_share"] * rated
    np.testing.assert_allclose(ts["tau"], np.clip(u, -limit, limit), rtol=1e-9, atol=1e-9)
    clipped = (np.abs(u) > limit).any(axis=1)
    np.testing.assert_array_equal(ts["clipped.clipped"] > 0.5, clipped)
    return metrics


def test_a_registered_controller_runs_through_adcc_run_and_compare(tmp_path, registry_snapshot):
    CONTROLLERS.register(ClippedPD)
    path = _scenario(tmp_path, "clipped_pd")
    rc, _, err = call(["run", str(path), "--out", str(tmp_path / "run"), "--quiet"])
    assert rc in (0, 4), err  # a PD without gravity on a 0.4 s run: judged as adcc's own are
    metrics = _check_run(tmp_path / "run", "clipped_pd")
    assert metrics["status"] == ("ok" if rc == 0 else "implausible")
    rc, _, err = call(["compare", str(path), "--controllers", "clipped_pd,pd",
                       "--out", str(tmp_path / "cmp"), "--no-plots", "--quiet"])  # fmt: skip
    assert rc == 0, err
    rows = list(csv.DictReader((tmp_path / "cmp" / "comparison.csv").open()))
    assert [r["controller"] for r in rows] == ["clipped_pd", "pd"]
    assert rows[0]["status"] == metrics["status"]
    assert float(rows[0]["clipped.clipped_time"]) == pytest.approx(
        metrics["clipped.clipped_time"], rel=1e-12)  # fmt: skip


def test_a_bad_gain_of_its_own_is_one_line_naming_the_field(tmp_path, registry_snapshot):
    CONTROLLERS.register(ClippedPD)
    data = short_scenario(edits={"controller": {"type": "clipped_pd",
                                                "gains": {"torque_share": 1.5}}})  # fmt: skip
    rc, _, err = call(["validate", str(write_yaml(tmp_path / "bad.yaml", data))])
    assert rc == 2
    line = err.strip()
    assert "\n" not in line and "controller.gains.torque_share" in line and "1.5" in line
    data["controller"]["gains"] = {"kp": 3.0}  # pd's gain: not the clipped PD's
    rc, _, err = call(["validate", str(write_yaml(tmp_path / "bad.yaml", data))])
    assert rc == 2 and "controller.gains.kp" in err


def test_a_controller_named_by_its_import_path(tmp_path, registry_snapshot):
    assert sys.modules[MODULE].ClippedPD is ClippedPD
    kind = f"{MODULE}:ClippedPD"
    path = _scenario(tmp_path, kind)
    rc, _, err = call(["run", str(path), "--out", str(tmp_path / "run"), "--no-plots",
                       "--quiet"])  # fmt: skip
    assert rc in (0, 4), err
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["controller"] == "clipped_pd"
    assert CONTROLLERS.resolve(kind) is ClippedPD
    # and by --set, on another scenario
    base = write_yaml(tmp_path / "base.yaml", short_scenario(duration=0.2))
    rc, _, err = call(["run", str(base), "--set", f"controller.type={kind}", "--out",
                       str(tmp_path / "run2"), "--no-plots", "--quiet"])  # fmt: skip
    assert rc in (0, 4), err
    assert (tmp_path / "run2" / "metrics.json").exists()
    rc, _, err = call(["validate", str(base), "--set", "controller.type=nowhere:Nothing"])
    assert rc == 2 and "controller.type" in err and "nowhere:Nothing" in err


def test_a_controller_of_an_installed_packages_entry_point(tmp_path, monkeypatch,
                                                           registry_snapshot):  # fmt: skip
    """A package on sys.path with an ``adcc.controllers`` entry point (its dist-info, as pip
    writes it) adds ``plugin_pd`` without being imported by name anywhere."""
    site = tmp_path / "site"
    pkg = site / "my_adcc_plugin"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(
        textwrap.dedent(f"""
        from {MODULE} import ClippedPD

        class PluginPD(ClippedPD):
            name = "plugin_pd"
    """)
    )
    info = site / "my_adcc_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-adcc-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[adcc.controllers]\nplugin_pd = my_adcc_plugin:PluginPD\n"
    )
    monkeypatch.syspath_prepend(str(site))
    path = _scenario(tmp_path, "plugin_pd")
    rc, _, err = call(["run", str(path), "--out", str(tmp_path / "run"), "--no-plots",
                       "--quiet"])  # fmt: skip
    assert rc in (0, 4), err
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["controller"] == "plugin_pd"


def test_the_walkthrough_of_docs_extending_md_is_this_controller(tmp_path, monkeypatch,
                                                                 registry_snapshot):  # fmt: skip
    """The code of docs/extending.md §1-3, written to a module of its own and imported, gives
    the torque of the controller above (the page cannot drift from what runs)."""
    import importlib
    import re
    from pathlib import Path

    from adcc.types import make_observation, make_reference

    page = (Path(__file__).resolve().parents[1] / "docs" / "extending.md").read_text()
    body = page[: page.index("## 4. Run it")]
    code = "\n\n".join(re.findall(r"```python\n(.*?)```", body, flags=re.S))
    (tmp_path / "walkthrough_pd.py").write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))
    doc = importlib.import_module("walkthrough_pd")
    assert CONTROLLERS["clipped_pd"] is doc.ClippedPD  # its decorator registered it
    limit = np.array([3.0, 1.0])
    obs = make_observation(0.0, q=[0.31, -0.2], qdot=[0.5, 0.1])
    ref = make_reference(q_d=[0.30, -0.25], qdot_d=[0.0, 0.0])
    got = doc.ClippedPD(200.0, 25.0, limit).compute(obs, ref, dt=1e-3)
    want = ClippedPD(200.0, 25.0, limit).compute(obs, ref, dt=1e-3)
    np.testing.assert_array_equal(got.tau, want.tau)
    u = -200.0 * np.array([0.01, 0.05]) - 25.0 * np.array([0.5, 0.1])
    np.testing.assert_allclose(want.tau, np.clip(u, -limit, limit), rtol=1e-14)
    assert got.signals["clipped"] == want.signals["clipped"] == 1.0
