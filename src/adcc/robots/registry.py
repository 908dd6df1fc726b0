"""Registry of the built-in robots and loader of user URDF files.

Built-in robots (``ROBOTS``: name -> builder ``(payload: float = 0.0) -> Robot``):

* ``planar2``, ``planar3``: planar arms, see :mod:`adcc.robots.planar`.
* ``ur5``: Universal Robots UR5 from example-robot-data
  (``ur_description/urdf/ur5_robot.urdf``), tool frame ``tool0``.
* ``panda``: Franka Emika Panda from example-robot-data (``panda_description/urdf/panda.urdf``)
  with the two finger joints locked at 0 [m], tool frame ``panda_hand_tcp`` (7 joints).

Only the kinematic/dynamic model is parsed (no meshes). Parsed URDF models are cached; every
:class:`Robot` gets its own copy of the model and data.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import re
import site
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from adcc.exceptions import ConfigError, ModelError
from adcc.robots.planar import PLANAR2_DESCRIPTION, PLANAR3_DESCRIPTION, planar2, planar3
from adcc.robots.robot import Robot

__all__ = [
    "ROBOTS",
    "describe_robots",
    "find_example_robot_data_file",
    "load_robot",
    "load_urdf",
    "robot_names",
]

_ERD_DIST = "example-robot-data"
_ERD_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"

UR5_URDF = "ur_description/urdf/ur5_robot.urdf"
PANDA_URDF = "panda_description/urdf/panda.urdf"
UR5_Q_REST = (0.0, -1.57, 1.57, -1.57, -1.57, 0.0)  # [rad] tool pointing down (world −z)
PANDA_Q_REST = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)  # [rad] usual "ready" pose

#: Rated payloads [kg] from the makers' datasheets (UR5: 5 kg, Universal Robots; Panda: 3 kg,
#: Franka Emika); the plant accepts more (an overload study) and the scenario warns.
UR5_RATED_PAYLOAD = 5.0
PANDA_RATED_PAYLOAD = 3.0
UR5_DESCRIPTION = "Universal Robots UR5, 6 joints (example-robot-data), tool frame tool0"
PANDA_DESCRIPTION = (
    "Franka Emika Panda, 7 joints, fingers locked (example-robot-data), tool frame panda_hand_tcp"
)


# ------------------------------------------------------------------------- file lookup


def find_example_robot_data_file(relative: str) -> Path:
    """Locate a file of the example-robot-data distribution.

    Args:
        relative: Path relative to the ``robots`` folder, e.g.
            ``"ur_description/urdf/ur5_robot.urdf"``.

    Returns:
        Absolute path of the file.

    Raises:
        ModelError: The distribution or the file is not installed.
    """
    rel = Path(relative).as_posix().strip("/")
    found = _locate_erd_file(rel)
    if found is not None and found.is_file():
        return found
    raise ModelError(
        f"example-robot-data file {rel!r} not found "
        "(hint: `pip install example-robot-data`, which ships the URDF files under "
        "site-packages/cmeel.prefix/share/example-robot-data/robots)"
    )


@functools.lru_cache(maxsize=64)
def _locate_erd_file(rel: str) -> Path | None:
    """The file's absolute path, or None; cached: listing the distribution's ~10⁴ files costs
    tens of milliseconds, which a sweep would pay at every point."""
    try:
        files = importlib.metadata.files(_ERD_DIST) or []
    except importlib.metadata.PackageNotFoundError:
        files = []
    for f in files:
        if f.as_posix().endswith("/" + rel):
            p = Path(str(f.locate()))
            if p.is_file():
                return p.resolve()
    roots: list[str] = []
    try:
        roots += site.getsitepackages()
    except AttributeError:  # pragma: no cover - virtualenv without getsitepackages
        pass
    roots += [site.getusersitepackages(), *sys.path]
    for root in roots:
        if not root:
            continue
        p = Path(root) / _ERD_SUBDIR / rel
        if p.is_file():
            return p.resolve()
    return None


def _parse_reason(log: str, exc: Exception) -> str:
    """Why a URDF did not parse, in one short line: urdfdom's first ``Error:`` line (tinyxml's
    codes in words), else Pinocchio's message."""
    for line in log.splitlines():
        line = line.strip()
        if not line.startswith("Error:"):
            continue
        text = " ".join(line[len("Error:") :].split())
        xml = re.match(r"Error=XML_ERROR_(\w+) ErrorID=\d+ \(0x[0-9a-f]+\) Line number=(\d+)"
                       r"(?:: (.*))?", text)  # fmt: skip
        if xml:
            what = xml.group(1).lower().replace("_", " ")
            text = f"line {xml.group(2)}: {what}" + (f" ({xml.group(3)})" if xml.group(3) else "")
        return text[:160]
    return " ".join(str(exc).split())[:160]


@functools.lru_cache(maxsize=32)
def _parse_urdf_cached(path: str, mtime_ns: int) -> pin.Model:
    """Parse a URDF into a Pinocchio model (cached on path and modification time).

    What urdfdom and tinyxml print on a bad file (on file descriptor 2, from C++) is caught
    and becomes the error's reason, so the user sees one line.
    """
    del mtime_ns  # part of the cache key only
    with tempfile.TemporaryFile() as log:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(log.fileno(), 2)
        try:
            return pin.buildModelFromUrdf(path)
        except Exception as exc:  # pinocchio raises ValueError/RuntimeError on bad files
            os.dup2(saved, 2)
            log.seek(0)
            reason = _parse_reason(log.read().decode("utf-8", "replace"), exc)
            raise ModelError(f"cannot parse URDF {path!r}: {reason}") from exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _parse_urdf(path: Path) -> pin.Model:
    """Cached URDF parsing; the caller must copy the returned model before modifying it."""
    if not path.is_file():
        raise ModelError(f"URDF file not found: {str(path)!r}")
    path = path.resolve()
    return _parse_urdf_cached(str(path), path.stat().st_mtime_ns)


def _lock_joints(model: pin.Model, locked: dict[str, float], source: str) -> pin.Model:
    """Return ``model`` reduced by locking the named joints at the given values."""
    if not locked:
        return model
    q_ref = pin.neutral(model)
    ids = []
    for jname, value in locked.items():
        if not model.existJointName(jname):
            names = list(model.names)[1:]
            raise ModelError(
                f"{source}: cannot lock unknown joint {jname!r}; joints: {', '.join(names)}"
            )
        try:
            val = float(value)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"locked_joints.{jname}", value, "a number [rad] or [m]") from exc
        if not np.isfinite(val):
            raise ConfigError(f"locked_joints.{jname}", value, "a finite number [rad] or [m]")
        jid = model.getJointId(jname)
        joint = model.joints[jid]
        if joint.nq == 1:
            q_ref[joint.idx_q] = val
        elif joint.nq == 2 and joint.nv == 1:  # continuous joint: (cos, sin)
            q_ref[joint.idx_q : joint.idx_q + 2] = (np.cos(val), np.sin(val))
        else:
            raise ModelError(
                f"{source}: cannot lock multi-DOF joint {jname!r} ({joint.shortname()})"
            )
        ids.append(jid)
    return pin.buildReducedModel(model, sorted(ids), q_ref)


# ------------------------------------------------------------------------------ loaders


def load_urdf(
    path: str | os.PathLike[str],
    tool_frame: str,
    payload: float = 0.0,
    locked_joints: dict[str, float] | None = None,
    name: str | None = None,
    planar: bool = False,
) -> Robot:
    """Load a fixed-base, all-revolute arm from a URDF file.

    Rated torques, velocity limits and joint limits come from the URDF ``<limit>`` tags.
    With ``planar`` the arm moves in the world x–z plane: every joint axis must be parallel to
    world y (checked at q = 0); the task is then x, z (and, with 3 or more joints, the tool's
    angle about y), as for the registry's planar arms.

    Args:
        path: URDF file.
        tool_frame: Name of the tool frame (a link or joint name of the URDF).
        payload: Point mass [kg] at the tool frame origin (plant only), ``>= 0``.
        locked_joints: Joints to lock, name -> value ([rad] or [m]); they are removed with
            ``pin.buildReducedModel`` (e.g. gripper fingers or continuous joints).
        name: Robot name; default: the file stem.
        planar: Plan and control the arm as a planar arm (``robot.planar``).

    Returns:
        The :class:`Robot`.

    Raises:
        ModelError: Missing or unparsable file, unknown tool frame (the message lists the
            available frames), non-revolute or continuous joint (named), unknown locked joint,
            unusable limits.
        ConfigError: Negative or non-finite payload, bad locked-joint value.
    """
    p = Path(path).expanduser()
    model = _parse_urdf(p)
    model = _lock_joints(model, dict(locked_joints or {}), f"URDF {str(p)!r}")
    stem = p.stem
    robot = Robot(
        model,
        tool_frame,
        name=name if name is not None else stem,
        description=f"user URDF {p.name} ({model.nv} joints, tool frame {tool_frame})",
        payload=payload,
        planar=planar,
        orientation_dim=(1 if model.nv >= 3 else 0) if planar else None,
    )
    robot.urdf_path = str(p)
    if planar:
        axes = joint_axes(model)
        off = np.abs(np.abs(axes[:, 1]) - 1.0)
        if (off > 1e-9).any():
            k = int(np.argmax(off))
            raise ConfigError("robot.planar", True, "joint axes all along world y at q = 0",
                              hint=f"joint {robot.joint_names[k]!r} turns about "
                              f"{np.round(axes[k], 6).tolist()}")  # fmt: skip
    return robot


def joint_axes(model: pin.Model) -> np.ndarray:
    """The world-frame rotation axis (3,) of every revolute joint at q = 0, shape (n, 3)."""
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, model.njoints - 1, pin.LOCAL_WORLD_ALIGNED)
    return np.ascontiguousarray(J[3:].T)  # column k: joint k's axis (the angular part)


def _ur5(payload: float = 0.0) -> Robot:
    """Universal Robots UR5 (example-robot-data), tool frame ``tool0``."""
    model = _parse_urdf(find_example_robot_data_file(UR5_URDF))
    robot = Robot(
        model,
        "tool0",
        name="ur5",
        description=UR5_DESCRIPTION,
        payload=payload,
        q_rest=UR5_Q_REST,
        orientation_dim=3,
        rated_payload=UR5_RATED_PAYLOAD,
    )
    robot.urdf_path = str(find_example_robot_data_file(UR5_URDF))
    return robot


def _panda(payload: float = 0.0) -> Robot:
    """Franka Emika Panda (example-robot-data), fingers locked, tool frame ``panda_hand_tcp``."""
    model = _parse_urdf(find_example_robot_data_file(PANDA_URDF))
    model = _lock_joints(model, {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}, "panda")
    robot = Robot(
        model,
        "panda_hand_tcp",
        name="panda",
        description=PANDA_DESCRIPTION,
        payload=payload,
        q_rest=PANDA_Q_REST,
        orientation_dim=3,
        rated_payload=PANDA_RATED_PAYLOAD,
    )
    robot.urdf_path = str(find_example_robot_data_file(PANDA_URDF))
    return robot


ROBOTS: dict[str, Callable[..., Robot]] = {
    "planar2": planar2,
    "planar3": planar3,
    "ur5": _ur5,
    "panda": _panda,
}

#: The joints of each registered robot (known without building it: a scenario's per-joint
#: lists are checked against it before anything is built).
JOINTS = {"planar2": 2, "planar3": 3, "ur5": 6, "panda": 7}
#: The registered robots that move in the world x–z plane (their paths have one coordinate).
PLANAR = frozenset({"planar2", "planar3"})

_DESCRIPTIONS = {
    "planar2": PLANAR2_DESCRIPTION,
    "planar3": PLANAR3_DESCRIPTION,
    "ur5": UR5_DESCRIPTION,
    "panda": PANDA_DESCRIPTION,
}


def joint_count(model: str | None = None, urdf: str | None = None) -> int | None:
    """The number of joints of a registered robot or of a URDF file (parsed, cached), or None
    if it cannot be told without an error (which building the robot then reports)."""
    if model is not None:
        return JOINTS.get(model)
    if urdf is None:
        return None
    try:
        return int(_parse_urdf(Path(urdf).expanduser()).nq)
    except (ModelError, OSError):
        return None


def robot_names() -> list[str]:
    """Names of the registered robots, in registry order."""
    return list(ROBOTS)


def describe_robots() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every registered robot, for a CLI listing.

    Does not build the robots.
    """
    out = []
    for rname, builder in ROBOTS.items():
        desc = _DESCRIPTIONS.get(rname)
        if desc is None:
            doc = (builder.__doc__ or "").strip()
            desc = doc.splitlines()[0] if doc else ""
        out.append((rname, desc))
    return out


def load_robot(name: str, payload: float = 0.0) -> Robot:
    """Build a registered robot.

    Args:
        name: One of :func:`robot_names`.
        payload: Point mass [kg] at the tool frame origin (plant only), ``>= 0``.

    Returns:
        A new :class:`Robot` (own model and data).

    Raises:
        ConfigError: Unknown name, negative payload.
        ModelError: The model files cannot be found or parsed.
    """
    builder = ROBOTS.get(name) if isinstance(name, str) else None
    if builder is None:
        raise ConfigError(
            "robot.name", name, f"one of {robot_names()}", "or use load_urdf for a URDF file"
        )
    return builder(payload=payload)
