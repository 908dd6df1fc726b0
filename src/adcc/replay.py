"""A 3D replay of a run: one self-contained HTML page that plays the arm in any browser, offline.

The page is MeshCat's viewer (three.js, the viewer of Pinocchio's ``MeshcatVisualizer``,
bundled in the ``meshcat`` package and inlined into the page), fed with MeshCat's own scene
commands (msgpack, as its server sends them), and a small player of adcc's own beside it: play,
pause, speed, a time slider (``<input type="range">``), the time, the forces and the status.
Nothing is fetched at view time.

What the scene holds:

* the arm from its URDF's visual meshes (Pinocchio's geometry model, loaded by coal), each
  stored once as float32 vertices and 32-bit triangle indices (the COLLADA text of the
  UR5's meshes is 6.7 MB, their arrays 1.7 MB before compression); an arm without meshes (the
  planar arms, a URDF whose meshes cannot be found) is drawn as capsules between its joints;
* a magenta ball at the tool frame (placed from the joint angles by Pinocchio's kinematics,
  like the links: the browser test compares its drawn position with the recorded one);
* the surface over the part of its chart the run used, with its gaps and extent cut out and
  its stiffness patches shaded (the contact law's own stiffness at each vertex, 0: no surface);
* the planned path (the wanted chart coordinates at the wanted depth, purple) and the tool's
  trace (orange);
* arrows from the tool into the surface, along its normal: the force the tool presses with,
  wanted (a wide translucent green cone) and measured by the controller's sensor (bias, noise
  and filter included; a thin red cone inside it), :data:`ARROW_M_PER_N` metres per newton,
  drawn over the meshes like the tool ball.

The run is decimated to :data:`FPS` frames per second: each frame stores every link's pose
(12 float32); the scene and the poses are zlib-compressed (a 10 s UR5 run about 2.2 MB, a
120 s run about 3.2 MB: ``benchmarks/bench_replay.py``). The force strip
under the player draws the whole run's envelope (the peak at first contact stays visible
between frames).
"""

from __future__ import annotations

import base64
import html
import json
import os
import re
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from adcc.drawing import envelope

if TYPE_CHECKING:
    from adcc.contact import ContactModel
    from adcc.robots.robot import Robot
    from adcc.sim.record import RunRecord

__all__ = [
    "ARROW_M_PER_N",
    "CONTACT_FORCE",
    "FPS",
    "ReplayScene",
    "compute_scene",
    "replay_html",
    "write_replay",
]

#: Frames per second of the replay (the run is sampled at these instants).
FPS = 30
#: The true normal force [N] above which the readout says "in contact" (a force of 1e-13 N at
#: a grazing start is no contact a user would see).
CONTACT_FORCE = 1e-6
#: Length of a force arrow per newton [m/N] (capped at :data:`_ARROW_MAX` metres).
ARROW_M_PER_N = 0.01
_ARROW_MAX = 0.4
_TOOL_COLOR = 0xFF00FF  # the tool ball: a colour nothing else in the scene has
_TOOL_RADIUS = 0.015  # [m]
_LINK_COLORS = (0xB8C4CE, 0x8FA3B5)
_GRID = 81  # vertices per side of the surface's mesh
_STRIP_POINTS = 800  # points of each curve of the force strip (envelope)


@dataclass(frozen=True)
class ReplayScene:
    """What the replay page shows.

    Attributes:
        commands: MeshCat scene commands (msgpack bytes), in the order they are sent.
        paths: MeshCat paths of the objects that move, in the order of ``poses``' second axis.
        t: Frame times (F,) [s].
        poses: Each moving object's pose at each frame, (F, M, 12) float32: the rotation's
            columns, then the position [m] (a 4x4 matrix's first three rows, column-major).
        strip: Curves of the force strip: ``t`` [s] and ``f_nd``, ``f_n``, ``f_measured`` [N]
            (the run's envelope, not the frames).
        readout: Per frame: ``f_nd``, ``f_n``, ``f_measured`` [N], ``contact`` (0/1).
        info: Title, status, robot, duration and the units of the readout.
    """

    commands: tuple[bytes, ...]
    paths: tuple[str, ...]
    t: np.ndarray
    poses: np.ndarray
    strip: dict[str, list[float | None]]
    readout: dict[str, list[float | None] | list[int]]
    info: dict[str, Any]


def _import_meshcat() -> Any:
    """``meshcat``, imported once without the deprecation warning its server module raises
    on import (pyzmq's old event loop; adcc uses no server)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.commands
        import meshcat.geometry

    return meshcat


# --------------------------------------------------------------------------- the arm's shapes


@dataclass(frozen=True)
class _Shape:
    """A rigid shape on the arm: its MeshCat object, parent joint, placement in that joint."""

    name: str
    obj: Any  # a meshcat.geometry.Object
    joint: int
    placement: Any  # pin.SE3


def _package_dirs(urdf: Path) -> list[str]:
    """Where a URDF's ``package://`` meshes may be: its ancestors (example-robot-data keeps
    them four levels up: ``share/example-robot-data/robots/<robot>/urdf``)."""
    return [str(p) for p in list(urdf.parents)[:5]]


def _mesh_object(geometry: Any, scale: np.ndarray, color: int) -> Any | None:
    """A coal mesh as a MeshCat mesh of float32 vertices and uint32 indices, or None."""
    import meshcat.geometry as mg

    n_v = int(getattr(geometry, "num_vertices", 0))
    n_t = int(getattr(geometry, "num_tris", 0))
    if n_v == 0 or n_t == 0:
        return None
    vertices = np.asarray(geometry.vertices(), dtype=np.float64) * scale
    tris = (geometry.tri_indices(k) for k in range(n_t))
    faces = np.array([(tr[0], tr[1], tr[2]) for tr in tris], dtype=np.uint32)
    mesh = mg.TriangularMeshGeometry(vertices.astype(np.float32), faces)
    return mg.Mesh(mesh, mg.MeshLambertMaterial(color=color))


def _urdf_shapes(robot: Robot) -> list[_Shape]:
    """The arm's visual meshes (empty if it has no URDF or they cannot be loaded)."""
    urdf = getattr(robot, "urdf_path", None)
    if not urdf:
        return []
    import pinocchio as pin

    try:
        gmodel = pin.buildGeomFromUrdf(
            robot.model, str(urdf), pin.GeometryType.VISUAL, package_dirs=_package_dirs(Path(urdf))
        )
    except (ValueError, RuntimeError, OSError):
        return []
    shapes = []
    for k, o in enumerate(gmodel.geometryObjects):
        obj = _mesh_object(o.geometry, np.asarray(o.meshScale), _LINK_COLORS[k % 2])
        if obj is None:
            return []
        shapes.append(_Shape(f"link{k}", obj, int(o.parentJoint), o.placement))
    return shapes


def _capsule_shapes(robot: Robot) -> list[_Shape]:
    """Capsules from each joint to the next (the last to the tool frame) and a ball per joint."""
    import meshcat.geometry as mg
    import pinocchio as pin

    model = robot.model
    tool = model.frames[robot.tool_frame_id]
    shapes = []
    for j in range(1, model.njoints):
        children = [c for c in range(j + 1, model.njoints) if model.parents[c] == j]
        ends = [model.jointPlacements[c].translation for c in children]
        if not children and tool.parentJoint == j:
            ends = [tool.placement.translation]
        r = 0.03
        ball = mg.Mesh(mg.Sphere(1.25 * r), mg.MeshLambertMaterial(color=_LINK_COLORS[1]))
        shapes.append(_Shape(f"joint{j}", ball, j, pin.SE3.Identity()))
        for k, end in enumerate(ends):
            length = float(np.linalg.norm(end))
            if length < 1e-6:
                continue
            y = np.asarray(end) / length  # MeshCat's cylinder lies along its y axis
            x = np.cross(y, [0.0, 0.0, 1.0])
            if np.linalg.norm(x) < 1e-6:
                x = np.cross(y, [1.0, 0.0, 0.0])
            x /= np.linalg.norm(x)
            rot = np.column_stack([x, y, np.cross(x, y)])
            place = pin.SE3(rot, np.asarray(end) / 2.0)
            shapes.append(_Shape(f"link{j}_{k}", mg.Mesh(mg.Cylinder(length, r),
                          mg.MeshLambertMaterial(color=_LINK_COLORS[0])), j, place))  # fmt: skip
    return shapes


def _tool_shape(robot: Robot) -> _Shape:
    import meshcat.geometry as mg

    tool = robot.model.frames[robot.tool_frame_id]
    ball = mg.Mesh(
        mg.Sphere(_TOOL_RADIUS),  # drawn over the meshes (the tool frame is inside the flange)
        mg.MeshBasicMaterial(color=_TOOL_COLOR, transparent=True, depthTest=False),
    )
    return _Shape("tool", ball, int(tool.parentJoint), tool.placement)


# --------------------------------------------------------------------------- the surface


def _chart_box(contact: ContactModel, record: RunRecord) -> tuple[np.ndarray, np.ndarray]:
    """The part of the chart the run used (the tool's coordinates), widened.

    Raises:
        ValueError: The record has no finite tool position.
    """
    pos = record.position[np.isfinite(record.position).all(axis=1)]
    if pos.size == 0:
        raise ValueError("the record has no finite tool position")
    xc = contact.surface.compute_coordinates_array(pos)
    lo, hi = xc.min(axis=0), xc.max(axis=0)
    span = np.maximum(hi - lo, 0.0)
    margin = np.maximum(0.25 * span, 0.12)
    lo, hi = lo - margin, hi + margin
    period = np.asarray(contact.surface.chart_period(), dtype=float)
    for k in range(2):  # a closed chart direction (the sphere's longitude): at most one turn
        if np.isfinite(period[k]) and period[k] > 0 and hi[k] - lo[k] > period[k]:
            mid = 0.5 * (lo[k] + hi[k])
            lo[k], hi[k] = mid - 0.5 * period[k], mid + 0.5 * period[k]
    return lo, hi


def _surface_object(contact: ContactModel, record: RunRecord) -> Any:
    """The surface as a MeshCat mesh: gaps and extent cut out, stiffness shaded."""
    import meshcat.geometry as mg

    lo, hi = _chart_box(contact, record)
    a = np.linspace(lo[0], hi[0], _GRID)
    b = np.linspace(lo[1], hi[1], _GRID)
    surf = contact.surface
    points = np.empty((_GRID * _GRID, 3))
    k = np.empty(_GRID * _GRID)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            p = surf.compute_point(np.array([ai, bj]))
            points[i * _GRID + j] = p
            k[i * _GRID + j] = contact.stiffness_at(p)
    present = k > 0.0
    base = float(np.median(k[present])) if present.any() else 1.0
    shade = np.clip(np.log10(np.where(present, k, base) / base), -1.0, 1.0)
    color = np.empty((k.size, 3))
    green = np.array([0.55, 0.75, 0.55])  # the base stiffness: green-grey
    color[:] = green
    stiffer, softer = shade > 0.02, shade < -0.02  # stiffer: redder; softer: bluer
    color[stiffer] = np.outer(shade[stiffer], (0.35, -0.45, -0.35)) + green
    color[softer] = np.outer(-shade[softer], (-0.35, -0.2, 0.4)) + green
    faces = []
    for i in range(_GRID - 1):
        for j in range(_GRID - 1):
            v00, v01 = i * _GRID + j, i * _GRID + j + 1
            v10, v11 = v00 + _GRID, v01 + _GRID
            if present[[v00, v01, v10, v11]].all():
                faces += [(v00, v10, v11), (v00, v11, v01)]
    if not faces:
        faces = [(0, 0, 0)]
    mesh = mg.TriangularMeshGeometry(points.astype(np.float32),
                                     np.asarray(faces, dtype=np.uint32), color=color)  # fmt: skip
    material = mg.MeshLambertMaterial(vertexColors=True, opacity=0.85)
    return mg.Mesh(mesh, material)


def _planned_points(contact: ContactModel, record: RunRecord) -> np.ndarray:
    """The planned tool positions (N, 3) [m]: the wanted coordinates at the wanted depth (a
    planar task's second coordinate is the tool's own)."""
    surf = contact.surface
    ok = np.isfinite(record.position).all(axis=1) & np.isfinite(record.x_cd).all(axis=1)
    xc = surf.compute_coordinates_array(record.position[ok])
    if record.x_cd.shape[1] == 2:
        xc = np.array(record.x_cd[ok], dtype=float)
    else:  # the chart coordinate the task uses: the one the record's x_c is
        err = np.nanmean(np.abs(xc - record.x_c[ok, :1]), axis=0)
        xc[:, int(np.argmin(err))] = record.x_cd[ok, 0]
    depth = np.nan_to_num(record.depth_d[ok])
    return np.array([surf.compute_point(x, d) for x, d in zip(xc, depth, strict=True)])


def _line(points: np.ndarray, color: int, linewidth: float = 2.0) -> Any:
    import meshcat.geometry as mg

    pts = np.ascontiguousarray(points, dtype=np.float32)
    return mg.Line(mg.PointsGeometry(pts.T), mg.LineBasicMaterial(color=color, linewidth=linewidth))


def _arrow(color: int, opacity: float) -> Any:
    """A unit cone along +y (its tip at +0.5), scaled per frame to the force; drawn over the
    meshes (the arm stands above the contact point)."""
    import meshcat.geometry as mg

    return mg.Mesh(mg.Cylinder(1.0, radiusTop=0.0, radiusBottom=1.0),
                   mg.MeshBasicMaterial(color=color, opacity=opacity, transparent=True,
                                        depthTest=False))  # fmt: skip


# --------------------------------------------------------------------------- the frames


def _frame_indices(t: np.ndarray, fps: int) -> np.ndarray:
    if t.size == 0:
        return np.zeros(0, dtype=int)
    want = np.arange(t[0], t[-1] + 0.5 / fps, 1.0 / fps)
    idx = np.clip(np.searchsorted(t, want), 0, t.size - 1)
    return np.unique(np.append(idx, t.size - 1))


def _arrow_pose(base: np.ndarray, direction: np.ndarray, force: float,
                width: float) -> np.ndarray:  # fmt: skip
    """The 3x4 pose of a unit arrow scaled to ``force`` [N] along ``direction`` from ``base``
    (``width`` [m] at its base; a non-finite force: no arrow)."""
    if not np.isfinite(force) or not np.isfinite(base).all() or not np.isfinite(direction).all():
        return np.zeros((3, 4))
    length = float(np.clip(abs(force) * ARROW_M_PER_N, 0.0, _ARROW_MAX))
    y = direction * (1.0 if force >= 0 else -1.0)
    x = np.cross(y, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(y, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    width = width if length > 0 else 0.0
    rot = np.column_stack([x * width, y * max(length, 1e-9), z * width])
    return np.column_stack([rot, base + y * length / 2.0])


def _measured_force(record: RunRecord) -> np.ndarray:
    """The normal force the controller's sensor reported [N] (the true one where none)."""
    sensed = record.signal("sensor.f_n")
    return np.asarray(sensed if sensed is not None else record.f_n, dtype=float)


def compute_scene(
    robot: Robot, contact: ContactModel, record: RunRecord, status: str, title: str,
    fps: int = FPS,
) -> ReplayScene:  # fmt: skip
    """The replay of a run.

    Args:
        robot: The run's arm (the plant's: its URDF gives the meshes).
        contact: The run's contact model (surface and stiffness).
        record: The run's record.
        status: The run's status (``metrics.json``).
        title: The page's title (the scenario's name).
        fps: Frames per second.
    """
    _import_meshcat()
    import meshcat.commands as mc
    import pinocchio as pin
    import umsgpack
    from meshcat.path import Path as MPath

    shapes = _urdf_shapes(robot)
    meshes = "visual meshes" if shapes else "capsules"
    shapes = [*(shapes or _capsule_shapes(robot)), _tool_shape(robot)]
    commands = []

    def send(cmd: Any) -> None:
        commands.append(umsgpack.packb(cmd.lower()))

    def path(*names: str) -> Any:
        return MPath(("adcc", *names))

    for s in shapes:
        send(mc.SetObject(s.obj, path=path("robot", s.name)))
    send(mc.SetObject(_surface_object(contact, record), path=path("surface")))
    send(mc.SetObject(_line(_planned_points(contact, record), 0x7B3FE4), path=path("planned")))
    finite = np.isfinite(record.position).all(axis=1)
    _, trace = envelope(record.t[finite], record.position[finite], max_points=1500)
    send(mc.SetObject(_line(trace, 0xFF8C00), path=path("trace")))
    send(mc.SetObject(_arrow(0x1A9A1A, 0.45), path=path("wanted")))
    send(mc.SetObject(_arrow(0xD62020, 1.0), path=path("measured")))

    idx = _frame_indices(record.t, fps)
    model, data = robot.model, robot.model.createData()
    f_meas = _measured_force(record)
    poses = np.zeros((idx.size, len(shapes) + 2, 12), dtype=np.float32)
    joints = np.zeros((idx.size, model.njoints, 3))  # where the arm goes: the camera's view
    for f, i in enumerate(idx):
        pin.forwardKinematics(model, data, record.q[i])
        joints[f] = [data.oMi[j].translation for j in range(model.njoints)]
        for m, s in enumerate(shapes):
            pose = data.oMi[s.joint] * s.placement
            poses[f, m] = np.column_stack([pose.rotation, pose.translation]).ravel(order="F")
        into = -contact.surface.compute_normal(record.position[i])  # the press: into the surface
        base = record.position[i] + _TOOL_RADIUS * into  # from the tool ball's edge
        poses[f, -2] = _arrow_pose(base, into, float(record.f_nd[i]), 0.016).ravel("F")
        poses[f, -1] = _arrow_pose(base, into, float(f_meas[i]), 0.007).ravel("F")
    names = [*(f"adcc/robot/{s.name}" for s in shapes), "adcc/wanted", "adcc/measured"]

    t_s, curves = envelope(record.t, np.column_stack([record.f_nd, record.f_n, f_meas]),
                           max_points=_STRIP_POINTS)  # fmt: skip
    strip = {"t": _floats(t_s), "f_nd": _floats(curves[:, 0]), "f_n": _floats(curves[:, 1]),
             "f_measured": _floats(curves[:, 2])}  # fmt: skip
    readout: dict[str, list[float | None] | list[int]] = {
        "f_nd": _floats(record.f_nd[idx]), "f_n": _floats(record.f_n[idx]),
        "f_measured": _floats(f_meas[idx]),
        "contact": [int(x > CONTACT_FORCE) for x in record.f_n[idx]],
    }  # fmt: skip
    box = np.vstack([record.position, joints.reshape(-1, 3)])
    box = box[np.isfinite(box).all(axis=1)]  # a diverged run's last samples may not be
    if box.size == 0:
        box = np.zeros((1, 3))
    info = {"title": title, "status": status, "robot": robot.name, "meshes": meshes,
            "duration": float(record.t[-1]) if record.t.size else 0.0, "fps": fps,
            "center": _floats(0.5 * (box.min(axis=0) + box.max(axis=0))),
            "size": float(max(np.ptp(box, axis=0).max(), 0.3)),
            "tool": f"adcc/robot/{shapes[-1].name}"}  # fmt: skip
    return ReplayScene(tuple(commands), tuple(names), record.t[idx], poses, strip, readout, info)


def _floats(x: np.ndarray) -> list[float | None]:
    """Rounded floats for the page; a non-finite value is None (shown as —)."""
    return [round(float(v), 6) if np.isfinite(v) else None for v in np.ravel(x)]


# --------------------------------------------------------------------------- the page


def _viewer_js() -> str:
    """MeshCat's viewer bundle (three.js included), from the installed ``meshcat`` package."""
    meshcat = _import_meshcat()
    return (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def replay_html(scene: ReplayScene) -> str:
    """The self-contained page of ``scene`` (the viewer, the scene, the player)."""
    poses = np.ascontiguousarray(scene.poses, dtype="<f4").tobytes()
    payload = {
        "scene": _b64(zlib.compress(b"".join(scene.commands), 6)),
        "sizes": [len(c) for c in scene.commands],
        "paths": list(scene.paths),
        "t": _floats(scene.t),
        "poses": _b64(zlib.compress(poses, 6)),
        "strip": scene.strip,
        "readout": scene.readout,
        "info": scene.info,
    }
    # no "<" in the script's data: nothing in it can close or comment out the script
    data = json.dumps(payload, separators=(",", ":")).replace("<", "\\u003c")
    template = (Path(__file__).parent / "assets" / "replay.html").read_text(encoding="utf-8")
    parts = {"__TITLE__": html.escape(str(scene.info["title"])), "__VIEWER__": _viewer_js(),
             "__DATA__": data}  # fmt: skip
    return re.sub("__TITLE__|__VIEWER__|__DATA__", lambda m: parts[m.group(0)], template)


def write_replay(scene: ReplayScene, folder: str | Path) -> str:
    """Write ``replay.html`` into ``folder`` (the file replaced whole); returns its name."""
    target = Path(folder) / "replay.html"
    tmp = target.with_name(f".replay.html.{os.getpid()}.tmp")
    tmp.write_text(replay_html(scene), encoding="utf-8")
    os.replace(tmp, target)
    return target.name
