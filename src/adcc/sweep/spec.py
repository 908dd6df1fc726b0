"""The sweep file, dotted-field overrides, and the points of a sweep.

A sweep file (YAML, strict: unknown keys are errors) names a base scenario and what varies::

    base: ur5-plane-known-stiffness.yaml        # relative to the sweep file
    grid:                                        # every combination of these values
      surface.stiffness: [3.0e3, 1.0e4, 3.0e4]
    random:                                      # at every grid point, `samples` draws
      samples: 20
      seed: 0
      draws:
        robot.payload: {uniform: [0.0, 1.0]}     # [a, b]
        plant.disturbance.constant: {normal: [0.2, 0.05]}   # [mean, std]
        sensors.force.noise_std: {loguniform: [0.01, 0.3]}  # [a, b], 0 < a < b
    controllers: [adaptive_decentralized, pid]   # optional: each point runs under each

A dotted field addresses one value of the scenario (``task.force.end``; an index into a list:
``surface.point.2``). The same mechanism serves ``adcc run --set dotted.field=value``
(:func:`parse_assignment`, :func:`apply_overrides`).

Each run of the sweep (a point under one controller) has a stable id (:func:`run_id`): a hash
of the validated scenario it runs and the controller, so a rerun of the same sweep knows which
runs are done. Every run is validated (:func:`adcc.scenario.parse_scenario`) before any starts.

Random draws are reproducible and independent field by field: field ``f`` draws from
``numpy.random.default_rng([seed, crc32(f)])``, so adding a field or more samples leaves the
earlier samples' values (and ids) as they were. Grid points come in the order of
``itertools.product`` over the grid's fields as written; at each grid point sample ``k`` has
the same draws (common random numbers across grid points and controllers).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from adcc.exceptions import AdccError, ConfigError

#: The keys of a sweep file (a public contract); anything else is refused.
SWEEP_KEYS = ("base", "grid", "random", "controllers")
#: The keys of ``random``.
RANDOM_KEYS = ("samples", "seed", "draws")
#: Distributions of ``random.draws``: each takes two numbers.
DISTRIBUTIONS = {
    "uniform": "[a, b] with a < b",
    "loguniform": "[a, b] with 0 < a < b",
    "normal": "[mean, std] with std >= 0",
}
#: The most runs a sweep (or a study) may describe: each run's validated scenario is kept in
#: memory until it has run (a few kB each), and 100,000 runs of the 10 s UR5 scenario take
#: about 1.5 h on two cores. Split a larger study into several sweeps (their stores resume).
MAX_RUNS = 100_000
#: Columns of results.parquet that a swept field may not be named like.
RESERVED_COLUMNS = ("point_id", "point", "sample", "controller", "status", "message",
                    "build_time")  # fmt: skip

_FIELD = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*$")


# ------------------------------------------------------------------------------ overrides


def check_field(name: Any, where: str) -> str:
    """A dotted field name (``task.force.end``, ``surface.point.2``), or ConfigError.

    Args:
        name: The name as written.
        where: The field to name in the error (``--set``, ``grid``, ...).
    """
    if not isinstance(name, str) or not _FIELD.match(name):
        raise ConfigError(where, name, "a dotted scenario field such as task.duration or "
                          "surface.point.2")  # fmt: skip
    return name


def parse_assignment(text: str) -> tuple[str, Any]:
    """``dotted.field=value`` → (field, value); the value is read as YAML (a number, a string,
    ``null``, a list ``[1, 2]`` or a mapping ``{profile: constant, value: 5}``).

    Raises:
        ConfigError: no ``=``, a bad field name, an empty or unreadable value.
    """
    from adcc.scenario import load_yaml

    name, sep, raw = str(text).partition("=")
    if not sep or not raw.strip():
        raise ConfigError("--set", text, "dotted.field=value, e.g. task.duration=2.0")
    check_field(name.strip(), "--set")
    try:
        value = load_yaml(raw)
    except Exception:  # yaml.YAMLError and its kin
        raise ConfigError("--set", text, "a value that reads as YAML (a number, a word, "
                          "null, [a, b] or {key: value})") from None  # fmt: skip
    return name.strip(), value


def set_field(data: dict, name: str, value: Any) -> dict:
    """Set one dotted field of a scenario mapping, in place (returns ``data``).

    Mappings on the way are created where missing (or null); an integer part indexes a list.
    The last step uses :func:`adcc.scenario.merge_updates`, so a mapping value is merged key
    by key into the old one, except a force profile or a path (a mapping with ``profile``),
    which replaces it whole.

    Raises:
        ConfigError: an index into a list out of range, or a field inside a value that is
            neither a mapping nor a list.
    """
    from adcc.scenario import merge_updates

    parts = name.split(".")
    node: Any = data
    for i, key in enumerate(parts):
        last = i == len(parts) - 1
        prefix = ".".join(parts[:i]) or "scenario"
        if isinstance(node, list):
            if not node:
                raise ConfigError(name, value, f"an index into {prefix}, which is empty",
                                  hint=f"set the whole list: {prefix}=[...]")  # fmt: skip
            if not key.isdigit() or int(key) >= len(node):
                raise ConfigError(name, value, f"an index 0..{len(node) - 1} into {prefix} "
                                  f"(a list of {len(node)})")  # fmt: skip
            if last:
                node[int(key)] = value
                return data
            node = node[int(key)]
            continue
        if not isinstance(node, dict):
            raise ConfigError(name, value, f"a field of a mapping ({prefix} is "
                              f"{type(node).__name__} {node!r})")  # fmt: skip
        if last:
            merge_updates(node, {key: value})
            return data
        if node.get(key) is None:
            if parts[i + 1].isdigit():  # an index into a list that is not set
                where = ".".join(parts[: i + 1])
                raise ConfigError(name, value, f"an index into {where}, which is not set",
                                  hint=f"set the whole list: {where}=[...]")  # fmt: skip
            node[key] = {}
        node = node[key]
    return data  # pragma: no cover - the loop always returns


def apply_overrides(data: dict, overrides: dict[str, Any]) -> dict:
    """A deep copy of a scenario mapping with the dotted fields set, in order."""
    out = copy.deepcopy(data)
    for name, value in overrides.items():
        set_field(out, name, copy.deepcopy(value))
    return out


# ------------------------------------------------------------------------------ sweep file


@dataclass(frozen=True)
class Draw:
    """One field of ``random.draws``.

    Attributes:
        field: The dotted scenario field.
        kind: ``uniform``, ``loguniform`` or ``normal``.
        a: Lower bound (uniform, loguniform) or mean (normal).
        b: Upper bound or standard deviation.
    """

    field: str
    kind: str
    a: float
    b: float

    def sample(self, seed: int, n: int) -> list[float]:
        """The first ``n`` values of this field's stream for ``seed`` (prefix-stable)."""
        rng = np.random.default_rng([int(seed), zlib.crc32(self.field.encode())])
        if self.kind == "uniform":
            values = rng.uniform(self.a, self.b, n)
        elif self.kind == "loguniform":
            values = np.exp(rng.uniform(math.log(self.a), math.log(self.b), n))
        else:
            values = rng.normal(self.a, self.b, n)
        return [float(v) for v in values]

    def describe(self) -> str:
        """``uniform [a, b]``, ``normal (m, s)``: for the summary."""
        if self.kind == "normal":
            return f"normal(mean {self.a:g}, std {self.b:g})"
        return f"{self.kind} [{self.a:g}, {self.b:g}]"


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file.

    Attributes:
        path: The sweep file.
        base_path: The base scenario file.
        base: The base scenario's mapping (parsed YAML, not validated alone).
        grid: Field → values, in the file's order.
        samples: Draws per grid point (0 without ``random``).
        seed: Seed of the draws.
        draws: The random fields.
        controllers: The controller types each point runs under, or None (the scenario's).
    """

    path: Path
    base_path: Path
    base: dict
    grid: dict[str, list]
    samples: int = 0
    seed: int = 0
    draws: tuple[Draw, ...] = ()
    controllers: tuple[str, ...] | None = None

    @property
    def size(self) -> int:
        """The number of runs the file describes (what :func:`expand` gives, before it
        validates them)."""
        points = math.prod(len(v) for v in self.grid.values()) if self.grid else 1
        return points * (self.samples if self.draws else 1) * len(self.controllers or (None,))

    @property
    def name(self) -> str:
        """The sweep's name: its file's stem."""
        return self.path.stem

    @property
    def fields(self) -> list[str]:
        """The swept fields: grid fields, then random ones."""
        return [*self.grid, *(d.field for d in self.draws)]


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _unique(values: list) -> bool:
    keys = [json.dumps(v, sort_keys=True, default=str) for v in values]
    return len(set(keys)) == len(keys)


def _check_name(name: Any, where: str) -> str:
    check_field(name, where)
    if name in RESERVED_COLUMNS:
        raise ConfigError(f"{where}.{name}", name, "a scenario field that is not a column name "
                          f"of results.parquet {list(RESERVED_COLUMNS)}",
                          hint="to run each point under several controllers, use "
                          "controllers: [...] or grid controller.type")  # fmt: skip
    return name


def _parse_random(raw: Any) -> tuple[int, int, tuple[Draw, ...]]:
    if not isinstance(raw, dict):
        raise ConfigError("random", raw, "a mapping {samples: N, seed: S, draws: {...}}")
    for key in raw:
        if key not in RANDOM_KEYS:
            raise ConfigError(f"random.{key}", raw[key], "no such field",
                              hint=f"random has {list(RANDOM_KEYS)}")  # fmt: skip
    samples = raw.get("samples")
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise ConfigError("random.samples", samples, "an integer >= 1")
    seed = raw.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError("random.seed", seed, "an integer >= 0")
    draws_raw = raw.get("draws")
    if not isinstance(draws_raw, dict) or not draws_raw:
        raise ConfigError("random.draws", draws_raw,
                          "a mapping {dotted.field: {uniform: [a, b]}, ...} of at least one "
                          "field")  # fmt: skip
    draws = []
    for name, spec in draws_raw.items():
        _check_name(name, "random.draws")
        where = f"random.draws.{name}"
        if not isinstance(spec, dict) or len(spec) != 1:
            raise ConfigError(where, spec, "one of {uniform: [a, b]}, {loguniform: [a, b]}, "
                              "{normal: [mean, std]}")  # fmt: skip
        ((kind, args),) = spec.items()
        if kind not in DISTRIBUTIONS:
            raise ConfigError(f"{where}.{kind}", args, "no such distribution",
                              hint=f"one of {list(DISTRIBUTIONS)}")  # fmt: skip
        ok = (isinstance(args, list) and len(args) == 2 and all(_number(x) for x in args)
              and all(math.isfinite(x) for x in args)
              and math.isfinite(float(args[1]) - float(args[0])))  # fmt: skip
        if ok:
            a, b = float(args[0]), float(args[1])
            ok = (a < b if kind == "uniform" else 0 < a < b if kind == "loguniform"
                  else b >= 0)  # fmt: skip
        if not ok:
            raise ConfigError(f"{where}.{kind}", args, f"two finite numbers {DISTRIBUTIONS[kind]}",
                          hint="b - a must be finite too")  # fmt: skip
        draws.append(Draw(name, kind, a, b))
    return samples, seed, tuple(draws)


def parse_sweep(data: Any, path: str | Path) -> SweepSpec:
    """Validate a sweep mapping (parsed YAML) read from ``path``.

    Raises:
        ConfigError: an unknown key, a bad value, or a base scenario that cannot be read.
    """
    from adcc.controllers import CONTROLLERS
    from adcc.scenario import load_yaml, read_scenario_text

    path = Path(path)
    if not isinstance(data, dict):
        raise ConfigError("sweep", type(data).__name__,
                          "a mapping with base and grid, random or controllers")  # fmt: skip
    for key in data:
        if key not in SWEEP_KEYS:
            raise ConfigError(str(key), data[key], "no such field",
                              hint=f"a sweep file has {list(SWEEP_KEYS)}")  # fmt: skip
    base = data.get("base")
    if not isinstance(base, str) or not base:
        raise ConfigError("base", base, "the path of a scenario YAML file (relative to the "
                          "sweep file)", hint="this field is required")  # fmt: skip
    base_path = Path(base) if Path(base).is_absolute() else path.parent / base
    if not base_path.is_file():
        raise ConfigError("base", base, f"an existing scenario file (looked for {base_path})")
    try:
        base_text = read_scenario_text(base_path)  # size cap, UTF-8
    except ConfigError as err:  # the same checks, named for the field
        raise ConfigError("base", base, err.expected, hint=err.hint) from None
    try:
        base_data = load_yaml(base_text, source=str(base_path))
    except Exception:  # yaml.YAMLError and its kin
        raise ConfigError("base", base, "a scenario file that reads as YAML") from None
    if not isinstance(base_data, dict):
        raise ConfigError("base", base, "a scenario file (a mapping of fields)")
    grid_raw = data.get("grid", {})
    if not isinstance(grid_raw, dict) or ("grid" in data and not grid_raw):
        raise ConfigError("grid", grid_raw, "a non-empty mapping {dotted.field: [values, ...]}",
                          hint="leave grid out to sweep draws or controllers only")  # fmt: skip
    grid = {}
    for name, values in grid_raw.items():
        _check_name(name, "grid")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"grid.{name}", values, "a non-empty list of values")
        if not _unique(values):
            raise ConfigError(f"grid.{name}", values, "each value once")
        grid[name] = values
    draws: tuple[Draw, ...] = ()
    samples, seed = 0, 0
    if data.get("random") is not None:
        samples, seed, draws = _parse_random(data["random"])
    for d in draws:
        if d.field in grid:
            raise ConfigError(f"random.draws.{d.field}", {d.kind: [d.a, d.b]},
                              "a field that is not in grid too",
                              hint=f"{d.field} is swept in grid: keep it in one of "
                              "the two")  # fmt: skip
    controllers = data.get("controllers")
    if controllers is not None:
        known = sorted(CONTROLLERS)
        if not isinstance(controllers, list) or not controllers:
            raise ConfigError("controllers", controllers, f"a non-empty list of {known}")
        for name in controllers:
            if name not in CONTROLLERS:
                raise ConfigError("controllers", controllers, f"names of {known}",
                                  hint=f"{name!r} is not a controller type")  # fmt: skip
        if len(set(controllers)) != len(controllers):
            raise ConfigError("controllers", controllers, "each controller once")
        swept = [f for f in [*grid, *(d.field for d in draws)]
                 if f == "controller" or f.startswith("controller.type")]  # fmt: skip
        if swept:
            raise ConfigError(
                "controllers",
                controllers,
                f"no {swept[0]} in grid or random.draws as well",
                hint="either list the controllers or sweep controller.type",
            )
        controllers = tuple(controllers)
    if not grid and not draws and controllers is None:
        raise ConfigError("sweep", str(path), "a grid, random draws or controllers to vary",
                          hint="to run the base scenario once, use adcc run")  # fmt: skip
    spec = SweepSpec(path, base_path, base_data, grid, samples, seed, draws, controllers)
    check_budget(spec)
    return spec


def check_budget(spec: SweepSpec, field: str | None = None) -> None:
    """Refuse a sweep of more than :data:`MAX_RUNS` runs before anything is drawn or built,
    naming the factor that asks for them (``field``, else the grid, ``random.samples`` or
    ``controllers``, whichever is largest)."""
    if spec.size <= MAX_RUNS:
        return
    points = math.prod(len(v) for v in spec.grid.values()) if spec.grid else 1
    factors = {"grid": points, "random.samples": spec.samples if spec.draws else 1,
               "controllers": len(spec.controllers or (None,))}  # fmt: skip
    name = field or max(factors, key=lambda k: factors[k])
    how = " × ".join(f"{v:,} ({k})" for k, v in factors.items() if v > 1)
    raise ConfigError(name, f"{spec.size:,} runs", f"at most {MAX_RUNS:,} runs ({how})",
                      hint="split the study into several sweeps")  # fmt: skip


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file (the points are checked by :func:`expand`).

    Raises:
        ConfigError: missing file, not YAML, or a bad field.
    """
    from adcc.scenario.load import read_yaml_file

    p = Path(path)
    if not p.is_file():
        raise ConfigError("sweep", str(p), "an existing YAML file")
    return parse_sweep(read_yaml_file(p, "sweep"), p)


# ------------------------------------------------------------------------------ points


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: a point under one controller.

    Attributes:
        run_id: Stable id (:func:`run_id`), the ``point_id`` column.
        point: Index of the point (grid point × sample), from 0.
        sample: Index of the random draw at its grid point (None without ``random``).
        controller: The controller type.
        params: The swept fields' values of the point.
        scenario: The point's scenario mapping (plain Python: it goes to a worker), before
            the controller is applied.
    """

    run_id: str
    point: int
    sample: int | None
    controller: str
    params: dict[str, Any]
    scenario: dict = field(repr=False)

    def describe(self) -> str:
        """``surface.stiffness=3000, controller pd``: for messages."""
        parts = [f"{k}={_short(v)}" for k, v in self.params.items()]
        return ", ".join([*parts, f"controller {self.controller}"])


def _short(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else json.dumps(value, default=str)


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, default=str, allow_nan=True, separators=(",", ":"))


def run_id(scenario_dump: dict, controller: str) -> str:
    """The stable id of a run: 16 hex digits of SHA-256 of its validated scenario and its
    controller (the same sweep point, the same id, on any machine and in any order)."""
    text = _canonical({"scenario": scenario_dump, "controller": controller})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def expand(spec: SweepSpec, points: int | None = None) -> list[SweepRun]:
    """Every run of the sweep, each validated as a full scenario, in a fixed order.

    Points: the grid's product (fields in the file's order), and at each grid point the
    ``random.samples`` draws; each point under each controller (``controllers``, or the
    scenario's own type).

    Args:
        spec: The sweep.
        points: Only the runs of the first ``points`` points (default: all).

    Raises:
        ConfigError: the first point that is not a valid scenario, naming the field and the
            point (its index, id and values); two runs with the same id.
    """
    from adcc.compare import scenario_for
    from adcc.scenario import parse_scenario

    if points is not None and points <= 0:
        return []
    check_budget(spec)
    draws = {d.field: d.sample(spec.seed, spec.samples) for d in spec.draws}
    combos = list(itertools.product(*spec.grid.values())) if spec.grid else [()]
    samples = range(spec.samples) if spec.draws else [None]
    total = len(combos) * len(samples)
    runs: list[SweepRun] = []
    seen: dict[str, int] = {}
    for g, combo in enumerate(combos):
        for s in samples:
            k = g * len(samples) + (0 if s is None else s)
            params = dict(zip(spec.grid, combo, strict=True))
            if s is not None:
                params.update({name: values[s] for name, values in draws.items()})
            label = ", ".join(f"{n}={_short(v)}" for n, v in params.items()) or "the base"
            try:
                data = apply_overrides(spec.base, params)
                scn = parse_scenario(data)
                kinds = spec.controllers or (scn.controller.type,)
                for kind in kinds:
                    adapted, note = scenario_for(scn, kind)
                    # under its own type the mapping is the parsed scenario's dump, which parses
                    # to itself (a test holds it): no second parse (about 0.2 s per 1,000 points)
                    same = kind == scn.controller.type
                    dump = adapted if same else parse_scenario(adapted).model_dump(by_alias=True)
                    rid = run_id(dump, kind)
                    if rid in seen:
                        why = f"point {k} repeats point {seen[rid]}"
                        if spec.controllers:  # another type may drop what the points differ in
                            why += f" under controller {kind}" + (f" ({note})" if note else "")
                        raise ConfigError("sweep", label, "points that differ",
                                          hint=why)  # fmt: skip
                    seen[rid] = k
                    runs.append(SweepRun(rid, k, s, kind, params, data))
            except ConfigError as err:
                where = f"sweep point {k} of {total}: {label}"
                hint = f"{where}; {err.hint}" if err.hint else where
                raise ConfigError(err.field, err.value, err.expected, hint=hint) from None
            except AdccError as err:  # pragma: no cover - parse_scenario raises ConfigError
                raise ConfigError("sweep", label, f"a valid point ({err})") from None
            if points is not None and k + 1 >= points:
                return runs
    return runs


def first_runs(runs: list[SweepRun]) -> list[SweepRun]:
    """The first run under each controller, in order: what :func:`check_builds` builds."""
    first: dict[str, SweepRun] = {}
    for run in runs:
        first.setdefault(run.controller, run)
    return list(first.values())


def build_error(scenario: dict, controller: str) -> ConfigError | None:
    """Build (and plan) a run without running it: the ConfigError of a bad value, or None.

    None also where the build fails for another reason (an unreachable target, the coupling
    check: the run will be a row that says so).
    """
    from adcc.compare import build_for
    from adcc.scenario import parse_scenario

    try:
        build_for(parse_scenario(scenario), controller)
    except ConfigError as err:
        return err
    except AdccError:  # not a bad value: the run will be a row that says so
        return None
    return None


def check_builds(runs: list[SweepRun], errors: list[ConfigError | None] | None = None) -> None:
    """Build (and plan) the first run under each controller, as a check before the sweep.

    :func:`expand` checks every point against the scenario's schema; what only building a
    run finds (a surface parameter its shape does not have, a gain the controller type does
    not have, too short a task) is found here for the first point of each controller, so a
    sweep with such a mistake stops at once (exit code 2). The same mistake at a later point
    only is a row ``refused``, as is anything else that cannot be built (an unreachable target,
    the coupling check).

    Args:
        runs: Every run of the sweep.
        errors: What :func:`build_error` gave for each of :func:`first_runs` where they were
            built elsewhere (the local pool's workers, :meth:`LocalPool.check
            <adcc.sweep.execute.LocalPool.check>`); default: they are built here.

    Raises:
        ConfigError: a bad value in the first run of a controller, naming the field and the
            point.
    """
    total = len({r.point for r in runs})
    firsts = first_runs(runs)
    if errors is not None and len(errors) != len(firsts):  # pragma: no cover - a caller's bug
        raise ValueError(f"{len(errors)} build errors for {len(firsts)} first runs")
    for k, run in enumerate(firsts):
        err = build_error(run.scenario, run.controller) if errors is None else errors[k]
        if err is not None:
            where = f"sweep point {run.point} of {total}: {run.describe()}"
            hint = f"{where}; {err.hint}" if err.hint else where
            raise ConfigError(err.field, err.value, err.expected, hint=hint) from None
