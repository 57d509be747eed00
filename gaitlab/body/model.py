"""The body in Pinocchio: one fixed-base model per stance leg (urdf → **model** → dynamics/).

:class:`StanceModel` wraps a ``pinocchio.Model`` built from the generated URDF together with
the index map between the public joint order (:data:`gaitlab.joints.JOINTS`) and the model's
own ``q``. :class:`GaitModel` holds the right- and left-stance models of one :class:`Body`.
Pinocchio is imported here and in the rigid-body dynamics modules (:mod:`gaitlab.dynamics.inverse`,
:mod:`gaitlab.dynamics.forward`, :mod:`gaitlab.dynamics.contact`, :mod:`gaitlab.dynamics.measured`,
:mod:`gaitlab.synthesis.tracking`, :mod:`gaitlab.synthesis.stepping`, :mod:`gaitlab.synthesis.stepping_compiled`); the layers above
(stance switching, synthesis, the viewer) reach placements through :class:`ChainModel`.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from gaitlab.body.anthropometry import Body, build_body
from gaitlab.body.chain import (
    ROOT_TRANSLATIONS,
    ChainSpec,
    floating_chain,
    stance_chain,
    with_translating_root,
)
from gaitlab.body.urdf import chain_to_urdf_string
from gaitlab.errors import ModelError, ShapeError
from gaitlab.joints import BODY_JOINTS, JOINTS, STANCES, Stance

__all__ = [
    "FLOATING_COORDINATES",
    "GRAVITY_MPS2",
    "ChainModel",
    "GaitModel",
    "StanceModel",
    "floating_model",
    "load_chain",
    "public_to_model_index",
]

#: Standard gravity [m/s²], along −z.
GRAVITY_MPS2 = 9.81
_SHARED_SIZE = 8
_shared = threading.local()  # GaitModel.shared: per-thread models, last _SHARED_SIZE bodies


def load_chain(spec: ChainSpec) -> pin.Model:
    """Build a Pinocchio model from a chain through its URDF text (the path every model takes)."""
    xml = chain_to_urdf_string(spec)
    try:
        model = pin.buildModelFromXML(xml)
    except Exception as exc:
        raise ModelError(f"Pinocchio could not load the URDF of {spec.name!r}: {exc}") from exc
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY_MPS2]), np.zeros(3))
    return model


def public_to_model_index(model: pin.Model, names: tuple[str, ...] = JOINTS) -> np.ndarray:
    """``idx`` such that ``q_model[idx[k]]`` is coordinate ``names[k]``.

    Coordinates map one to one with no sign change: the generated chains reverse the stance
    leg's axes instead (docs/conventions.md). Raises :class:`ModelError` if a name is missing
    or a joint is not a 1-DOF joint.
    """
    idx = np.empty(len(names), dtype=np.intp)
    for k, name in enumerate(names):
        if not model.existJointName(name):
            raise ModelError(f"model {model.name!r} has no joint {name!r}")
        jid = model.getJointId(name)
        if model.nqs[jid] != 1 or model.nvs[jid] != 1:
            raise ModelError(f"joint {name!r} of {model.name!r} is not a 1-DOF joint")
        idx[k] = model.idx_qs[jid]
    if sorted(idx.tolist()) != list(range(model.nq)):
        raise ModelError(f"model {model.name!r} has coordinates outside {', '.join(names)}")
    return idx


@dataclass(frozen=True, eq=False)
class ChainModel:
    """A Pinocchio model of a generated chain with its named coordinate order.

    Attributes:
        coordinates: the coordinate names in the order gaitlab uses for this model (for the
            stance models: :data:`gaitlab.joints.JOINTS`).
        model: the ``pinocchio.Model``.
        data: a ``pinocchio.Data`` for it, reused by the single-state helpers.
        index: coordinate order → model ``q`` index (:func:`public_to_model_index`).
    """

    coordinates: tuple[str, ...]
    model: Any
    data: Any = field(repr=False)
    index: np.ndarray = field(repr=False)
    _pools: dict[int, Any] = field(default_factory=dict, repr=False)
    _ids: dict[str, int] = field(default_factory=dict, repr=False)

    @classmethod
    def from_chain(cls, spec: ChainSpec, coordinates: tuple[str, ...], **kw: Any) -> Any:
        model = load_chain(spec)
        index = public_to_model_index(model, coordinates)
        index.setflags(write=False)
        return cls(coordinates=coordinates, model=model, data=model.createData(), index=index, **kw)

    def pool(self, threads: int) -> Any:
        """A ``pinocchio.ModelPool`` of ``threads`` model/data pairs, made once per size."""
        if threads not in self._pools:
            self._pools[threads] = pin.ModelPool(self.model, threads)
        return self._pools[threads]

    @property
    def n_coordinates(self) -> int:
        return len(self.coordinates)

    def _id(self, kind: str, name: str) -> int:
        key = f"{kind}:{name}"
        if key not in self._ids:
            exists = self.model.existFrame(name) if kind == "frame" else self.model.existJointName(name)
            if not exists:
                raise ModelError(f"model {self.model.name!r} has no {kind} {name!r}")
            get = self.model.getFrameId if kind == "frame" else self.model.getJointId
            self._ids[key] = int(get(name))
        return self._ids[key]

    def frame_placements(self, q: np.ndarray, names: Sequence[str]) -> np.ndarray:
        """(len(names), 4, 4) placements of the named link frames at coordinates ``q``, relative
        to the model's root [m]."""
        pin.framesForwardKinematics(self.model, self.data, self.to_model(q))
        return np.array([self.data.oMf[self._id("frame", n)].homogeneous for n in names])

    def joint_placements(self, q: np.ndarray, names: Sequence[str]) -> np.ndarray:
        """(len(names), 4, 4) placements of the named joints' frames at ``q``, relative to the root [m]."""
        pin.forwardKinematics(self.model, self.data, self.to_model(q))
        return np.array([self.data.oMi[self._id("joint", n)].homogeneous for n in names])

    def link_coms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Each link's centre of mass (3,) at ``q``, relative to the root [m], by link name."""
        pin.forwardKinematics(self.model, self.data, self.to_model(q))
        out = {}
        for frame in self.model.frames:
            if frame.type == pin.FrameType.BODY and frame.name != "floor":
                jid = frame.parentJoint
                out[frame.name] = self.data.oMi[jid].act(self.model.inertias[jid].lever)
        return out

    def to_model(self, values: np.ndarray) -> np.ndarray:
        """Values (..., n) in :attr:`coordinates` order → model order, for q, v, a or τ alike."""
        values = np.asarray(values, dtype=float)
        n = len(self.coordinates)
        if values.shape[-1] != n:
            raise ShapeError("joint values", f"(..., {n})", values.shape)
        out = np.empty_like(values)
        out[..., self.index] = values
        return out

    def to_public(self, values: np.ndarray) -> np.ndarray:
        """Model-order values (..., nq) → :attr:`coordinates` order."""
        values = np.asarray(values, dtype=float)
        n = len(self.coordinates)
        if values.shape[-1] != n:
            raise ShapeError("model joint values", f"(..., {n})", values.shape)
        return values[..., self.index]

    @property
    def total_mass_kg(self) -> float:
        return float(pin.computeTotalMass(self.model))


@dataclass(frozen=True, eq=False)
class StanceModel(ChainModel):
    """The body standing on one foot: fixed base at the ground pivot, public coordinates.

    With ``root="sliding"`` the pivot slides along the floor plane on two prismatic
    coordinates ``root_x``, ``root_z`` placed before the 11 public ones (real-data study mode).
    """

    stance: Stance = "right"

    @classmethod
    def from_body(cls, body: Body, stance: Stance, root: str = "fixed") -> StanceModel:
        spec = stance_chain(body, stance)
        if root == "fixed":
            return cls.from_chain(spec, JOINTS, stance=stance)
        if root == "sliding":
            return cls.from_chain(with_translating_root(spec), (*ROOT_TRANSLATIONS, *JOINTS), stance=stance)
        raise ModelError(f"root must be 'fixed' or 'sliding', got {root!r}")


#: Coordinates of the trunk-rooted floating model: mid-hip position, trunk pitch, body joints.
FLOATING_COORDINATES: tuple[str, ...] = (*ROOT_TRANSLATIONS, "trunk_pitch", *BODY_JOINTS)


def floating_model(body: Body) -> ChainModel:
    """The body rooted at its trunk on a sliding, pitching root (bottom-up inverse dynamics)."""
    return ChainModel.from_chain(floating_chain(body), FLOATING_COORDINATES)


@dataclass(frozen=True, eq=False)
class GaitModel:
    """Both stance models of one body.

    >>> gm = GaitModel.from_body(build_body(75.0, 1.75))
    >>> round(gm["left"].total_mass_kg, 9)
    75.0
    """

    body: Body
    right: StanceModel
    left: StanceModel

    @classmethod
    def from_body(cls, body: Body) -> GaitModel:
        return cls(body, StanceModel.from_body(body, "right"), StanceModel.from_body(body, "left"))

    @classmethod
    def shared(cls, body: Body) -> GaitModel:
        """A model of ``body`` kept for reuse by the calling thread (built once per distinct body).

        For loops that build the same body's model again and again (synthesis of a cohort,
        repeated walks). The models hold Pinocchio ``Data`` scratch space, so each thread has
        its own; the last :data:`_SHARED_SIZE` bodies are kept. Bodies are told apart by their
        generated chains (equal chains, equal model).
        """
        cache = _shared.__dict__.setdefault("models", OrderedDict())
        for model in cache.values():
            if model.body is body:  # the very same body object: no chains to compare
                return model
        key = (stance_chain(body, "right"), stance_chain(body, "left"))
        try:
            model = cache.pop(key)
        except TypeError:  # a chain holding something unhashable: no reuse
            return cls.from_body(body)
        except KeyError:
            model = cls.from_body(body)
        cache[key] = model
        while len(cache) > _SHARED_SIZE:
            cache.popitem(last=False)
        return model

    @classmethod
    def default(cls) -> GaitModel:
        """75 kg, 1.75 m, Winter table: the body of the committed URDFs."""
        return cls.from_body(build_body(75.0, 1.75))

    def __getitem__(self, stance: Stance) -> StanceModel:
        if stance == "right":
            return self.right
        if stance == "left":
            return self.left
        raise ModelError(f"stance must be one of {STANCES}, got {stance!r}")
