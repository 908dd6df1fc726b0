"""The values that flow between the parts of a run: Observation, Reference, Command.

Each has a typed, frozen Python form (NamedTuple) and a flat float64 layout that the compiled
loop passes between the compiled laws. The layouts are fixed by the number of joints n:

Observation, size ``3n + 20``::

    [t | q (n) | q̇ (n) | f (3) | f_n | R_s (9, row-major) | x_c (2) | δ | p (3) | τ_m (n)]

where τ_m is the torque each drive measures it applied over the last period (after its
actuator's limits).

Reference, size ``2n + 4``::

    [q_d (n) | q̇_d (n) | x_cd (2) | f_nd | δ_d]

A controller gets the Observation as its sensors report it and the Reference, and returns τ
(and its own named signals, recorded under its namespace).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from adcc._jit import inline


class Observation(NamedTuple):
    """What the controller's sensors report at one control instant.

    Attributes:
        t: Time [s].
        q: Joint positions, shape (n,) [rad].
        qdot: Joint velocities, shape (n,) [rad/s].
        force: Measured contact force on the tool, world frame, shape (3,) [N].
        f_n: Measured normal force magnitude [N].
        frame: Surface frame at the tool, columns (t1, t2, n_out), shape (3, 3) [-].
        x_c: Surface coordinates of the tool, shape (2,) [m].
        depth: Contact depth δ from the kinematics and the known surface geometry [m].
        position: Tool position, world frame, shape (3,) [m].
        torque: Torque each drive applied over the last period, as it measures it (after the
            actuator's limits), shape (n,) [N·m].
    """

    t: float
    q: np.ndarray
    qdot: np.ndarray
    force: np.ndarray
    f_n: float
    frame: np.ndarray
    x_c: np.ndarray
    depth: float
    position: np.ndarray
    torque: np.ndarray


class Reference(NamedTuple):
    """What the servos should follow at one control instant.

    Attributes:
        q_d: Desired joint positions, shape (n,) [rad].
        qdot_d: Desired joint velocities, shape (n,) [rad/s].
        x_cd: Desired surface coordinates, shape (2,) [m] (planar arms: the unused one is 0).
        f_nd: Wanted normal force [N].
        depth_d: Desired (scheduled) depth δ_d [m].
    """

    q_d: np.ndarray
    qdot_d: np.ndarray
    x_cd: np.ndarray
    f_nd: float
    depth_d: float


class Command(NamedTuple):
    """What a controller returns.

    Attributes:
        tau: Joint torques, shape (n,) [N·m].
        signals: The controller's own signals by name (e.g. ``"beta_hat"``), unprefixed.
    """

    tau: np.ndarray
    signals: dict


@inline
def observation_size(n: int) -> int:
    """Length of the flat Observation of an n-joint arm."""
    return 3 * n + 20


@inline
def reference_size(n: int) -> int:
    """Length of the flat Reference of an n-joint arm."""
    return 2 * n + 4


# offsets of the flat Observation (functions of n, usable in compiled code)
@inline
def obs_q(n: int) -> int:
    """Offset of q (n) in the flat Observation (t is at 0)."""
    return 1


@inline
def obs_qdot(n: int) -> int:
    """Offset of q̇ (n) in the flat Observation."""
    return 1 + n


@inline
def obs_force(n: int) -> int:
    """Offset of f (3) in the flat Observation."""
    return 1 + 2 * n


@inline
def obs_fn(n: int) -> int:
    """Offset of f_n in the flat Observation."""
    return 4 + 2 * n


@inline
def obs_frame(n: int) -> int:
    """Offset of R_s (9) in the flat Observation."""
    return 5 + 2 * n


@inline
def obs_xc(n: int) -> int:
    """Offset of x_c (2) in the flat Observation."""
    return 14 + 2 * n


@inline
def obs_depth(n: int) -> int:
    """Offset of δ in the flat Observation."""
    return 16 + 2 * n


@inline
def obs_position(n: int) -> int:
    """Offset of p (3) in the flat Observation."""
    return 17 + 2 * n


@inline
def obs_torque(n: int) -> int:
    """Offset of τ_m (n) in the flat Observation."""
    return 20 + 2 * n


# offsets of the flat Reference
@inline
def ref_q_d(n: int) -> int:
    """Offset of q_d (n) in the flat Reference."""
    return 0


@inline
def ref_qdot_d(n: int) -> int:
    """Offset of q̇_d (n) in the flat Reference."""
    return n


@inline
def ref_x_cd(n: int) -> int:
    """Offset of x_cd (2) in the flat Reference."""
    return 2 * n


@inline
def ref_f_nd(n: int) -> int:
    """Offset of f_nd in the flat Reference."""
    return 2 * n + 2


@inline
def ref_depth_d(n: int) -> int:
    """Offset of δ_d in the flat Reference."""
    return 2 * n + 3


def pack_observation(o: Observation) -> np.ndarray:
    """Flat layout of an :class:`Observation`."""
    return np.concatenate(
        [[o.t], o.q, o.qdot, o.force, [o.f_n], np.asarray(o.frame).ravel(), o.x_c, [o.depth],
         o.position, o.torque]
    ).astype(np.float64)  # fmt: skip


def observation_fields(n: int) -> dict[str, slice | int]:
    """Where each field of :class:`Observation` sits in the flat layout of an n-joint arm.

    Slices for vectors, ints for scalars; built from the offsets the compiled laws use.
    """
    return {
        "t": 0, "q": slice(1, 1 + n), "qdot": slice(1 + n, 1 + 2 * n),
        "force": slice(obs_force(n), obs_force(n) + 3), "f_n": obs_fn(n),
        "frame": slice(obs_frame(n), obs_frame(n) + 9), "x_c": slice(obs_xc(n), obs_xc(n) + 2),
        "depth": obs_depth(n), "position": slice(obs_position(n), obs_position(n) + 3),
        "torque": slice(obs_torque(n), obs_torque(n) + n),
    }  # fmt: skip


def unpack_observation(x: np.ndarray, n: int) -> Observation:
    """:class:`Observation` of a flat layout (copies)."""
    x = np.array(x, dtype=float)
    values: dict[str, Any] = {k: x[where] for k, where in observation_fields(n).items()}
    for key in ("t", "f_n", "depth"):
        values[key] = float(values[key])
    values["frame"] = values["frame"].reshape(3, 3)
    return Observation(**values)


def make_observation(
    t: float,
    q: ArrayLike,
    qdot: ArrayLike,
    force: ArrayLike | None = None,
    frame: ArrayLike | None = None,
    x_c: ArrayLike | None = None,
    depth: float = 0.0,
    position: ArrayLike | None = None,
    torque: ArrayLike | None = None,
) -> Observation:
    """An :class:`Observation` with defaults for what a joint-space test does not need."""
    f = np.zeros(3) if force is None else np.asarray(force, float)
    return Observation(
        t=float(t), q=np.asarray(q, float), qdot=np.asarray(qdot, float), force=f,
        f_n=float(np.linalg.norm(f)), frame=np.eye(3) if frame is None else np.asarray(frame),
        x_c=np.zeros(2) if x_c is None else np.asarray(x_c, float), depth=float(depth),
        position=np.zeros(3) if position is None else np.asarray(position, float),
        torque=np.zeros(np.size(q)) if torque is None else np.asarray(torque, float),
    )  # fmt: skip


def pack_reference(r: Reference) -> np.ndarray:
    """Flat layout of a :class:`Reference`."""
    return np.concatenate([r.q_d, r.qdot_d, r.x_cd, [r.f_nd, r.depth_d]]).astype(np.float64)


def unpack_reference(x: np.ndarray, n: int) -> Reference:
    """:class:`Reference` of a flat layout (copies)."""
    x = np.array(x, dtype=float)
    return Reference(q_d=x[:n], qdot_d=x[n : 2 * n], x_cd=x[2 * n : 2 * n + 2],
                     f_nd=float(x[2 * n + 2]), depth_d=float(x[2 * n + 3]))  # fmt: skip


def make_reference(
    q_d: ArrayLike,
    qdot_d: ArrayLike,
    x_cd: ArrayLike | None = None,
    f_nd: float = 0.0,
    depth_d: float = 0.0,
) -> Reference:
    """A :class:`Reference` with defaults for what a joint-space test does not need."""
    return Reference(q_d=np.asarray(q_d, float), qdot_d=np.asarray(qdot_d, float),
                     x_cd=np.zeros(2) if x_cd is None else np.asarray(x_cd, float),
                     f_nd=float(f_nd), depth_d=float(depth_d))  # fmt: skip
