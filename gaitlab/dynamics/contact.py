"""World-frame point forces on links, as Pinocchio wants them (model → **contact** → dynamics).

Pinocchio's ``rnea(model, data, q, v, a, fext)`` takes one spatial force per joint, expressed
in that joint's local frame about its origin. Ground reactions come as a force at the centre
of pressure in world axes; :func:`external_forces` does the conversion so nothing above this
module has to think about joint frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from gaitlab.body.model import ChainModel
from gaitlab.errors import ModelError

__all__ = ["PointForce", "external_forces"]


@dataclass(frozen=True)
class PointForce:
    """A force on ``link`` at a world point, plus a free moment, all in world axes.

    Attributes:
        link: the link the force acts on (``foot_r``, ...).
        point_m: (3,) application point [m], world.
        force_n: (3,) force on the link [N], world.
        moment_nm: (3,) free couple [N·m], world.
    """

    link: str
    point_m: np.ndarray
    force_n: np.ndarray
    moment_nm: np.ndarray


def external_forces(cm: ChainModel, forces: Sequence[PointForce]) -> Any:
    """``pinocchio.StdVec_Force`` for ``rnea(..., fext)`` at the kinematics currently in ``cm.data``.

    Call after ``pinocchio.forwardKinematics`` at the frame's ``q``. Each force goes to the
    joint that carries its link, as the wrench about that joint's origin in its local frame.
    """
    model, data = cm.model, cm.data
    fext = pin.StdVec_Force()
    fext.extend([pin.Force.Zero() for _ in range(model.njoints)])
    for f in forces:
        if not model.existBodyName(f.link):
            raise ModelError(f"model {model.name!r} has no link {f.link!r} to apply a force to")
        jid = model.frames[model.getBodyId(f.link)].parentJoint
        placement = data.oMi[jid]
        rot_t = placement.rotation.T
        lever = rot_t @ (np.asarray(f.point_m, dtype=float) - placement.translation)
        force_local = rot_t @ np.asarray(f.force_n, dtype=float)
        torque_local = np.cross(lever, force_local) + rot_t @ np.asarray(f.moment_nm, dtype=float)
        fext[jid] = fext[jid] + pin.Force(force_local, torque_local)
    return fext
