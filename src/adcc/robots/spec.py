"""``robot``: the arm of a scenario, a registered model or a URDF file with a tool frame."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictBool

from adcc.spec import Spec

__all__ = ["RobotSpec"]


class RobotSpec(Spec):
    """``robot``: a registry model (``adcc robots``) or a URDF with a tool frame; payload
    [kg] (a point mass at the tool frame, the plant's only); initial_q [rad].

    ``posture``: how a redundant arm's start posture is chosen when ``initial_q`` is not given:
    ``coupling`` (on its self-motion, the posture the per-joint gains hold best:
    :mod:`adcc.planning.posture`) or ``rest`` (the IK solution nearest the rest posture).
    """

    #: Name of a registered arm (``adcc robots``); exactly one of model and urdf.
    model: str | None = None
    #: Path of a URDF file (tool_frame then names its tool frame); exactly one of model and urdf.
    urdf: str | None = None
    #: Name of the URDF's frame at the tool, where the contact is (only with urdf, and needed
    #: there).
    tool_frame: str | None = None
    #: Mass [kg] of a point payload at the tool frame: the plant's only (a controller's nominal
    #: model has none).
    payload: float = Field(0.0, ge=0.0)
    #: Start posture [rad], one per joint; null: q_d(t0), the IK of the path's first point (raised
    #: by the approach's height), a redundant arm's chosen by posture.
    initial_q: list[float] | None = None
    #: A redundant arm's start posture without initial_q: ``coupling`` (the one the per-joint gains
    #: hold best, docs/derivation.md §8.2) or ``rest`` (the IK solution nearest the rest posture).
    posture: Literal["coupling", "rest"] = "coupling"
    #: A URDF chain whose joint axes are all along world y runs as a planar arm (x–z plane).
    planar: StrictBool = False

    def joint_count(self) -> int | None:
        """The arm's number of joints, without building it (None where that needs the
        build, which then says what is wrong)."""
        from adcc.robots.registry import joint_count

        return joint_count(self.model, self.urdf)
