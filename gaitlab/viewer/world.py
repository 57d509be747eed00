"""Where a walk's links are in the world (walk → **link placements** → scene).

:func:`frames_world` gives the world placement of every link frame in every frame of a walk,
from each frame's stance model moved by its stance pivot; :func:`accumulated_pivots` makes
those pivots for a trajectory that brings none. :func:`_as_walk` turns a
:class:`~gaitlab.synthesis.walk.Synthesis` or a :class:`~gaitlab.trajectory.Trajectory` into a
:class:`Walk`: its body with the condition named in its metadata applied, the body's models
and the link frames, ready for :mod:`gaitlab.viewer.scene` to draw. No meshcat here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

import gaitlab.loads as loads
from gaitlab.body.anthropometry import LINKS, Body, build_body, segment_kind
from gaitlab.body.model import GaitModel
from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.joints import N_JOINTS, STANCES
from gaitlab.synthesis.stance_switch import foot_points
from gaitlab.synthesis.walk import Synthesis
from gaitlab.trajectory import Trajectory
from gaitlab.viewer.base import ViewerError

#: Segment kind → the joint at its anatomical proximal end.
_PROXIMAL_JOINT = {
    "thigh": "hip",
    "shank": "knee",
    "foot": "ankle",
    "upper_arm": "shoulder",
    "forearm_hand": "elbow",
}


def _check_sequence(
    time_s: Any, stance: Any, angles_rad: Any, pivot_m: Any | None = None
) -> tuple[np.ndarray, ...]:
    time = np.asarray(time_s, dtype=float)
    if time.ndim != 1:
        raise ShapeError("time", "(T,)", time.shape)
    n = time.shape[0]
    st = np.asarray(stance).astype(str)
    if st.shape != (n,):
        raise ShapeError("stance", f"(T,) with T = {n}", st.shape)
    bad = ~np.isin(st, STANCES)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise TrajectoryError(f"stance must be 'right' or 'left', got {str(st[k])!r} at frame {k}")
    angles = np.asarray(angles_rad, dtype=float)
    if angles.shape != (n, N_JOINTS):
        raise ShapeError("angles", f"(T, {N_JOINTS}) with T = {n}", angles.shape)
    if pivot_m is None:
        return time, st, angles
    pivot = np.asarray(pivot_m, dtype=float)
    if pivot.shape != (n, 2):
        raise ShapeError("pivot", f"(T, 2) with T = {n}", pivot.shape)
    return time, st, angles, pivot


def frames_world(
    gait_model: GaitModel, time_s: Any, stance: Any, angles_rad: Any, pivot_m: Any
) -> dict[str, np.ndarray]:
    """World placement of every link frame in every frame.

    Args:
        gait_model: the (loaded) body's models.
        time_s: (T,) [s]; stance: (T,) ``right``/``left``; angles_rad: (T, 11) public order [rad].
        pivot_m: (T, 2) world (x, z) of the stance pivot [m] (:attr:`Synthesis.pivot_m`,
            :func:`accumulated_pivots`).

    Returns:
        link name → (T, 4, 4) homogeneous transforms: forward kinematics of each frame's stance
        model translated by its pivot, so the stance foot stays planted and the walker advances
        step by step.

    >>> frames = frames_world(GaitModel.default(), [0.0], ["right"], np.zeros((1, 11)), [[0.5, 0.0]])
    >>> frames["foot_r"][0, :3, 3].round(3).tolist()  # the right pivot, beside the mid-line
    [0.5, -0.084, 0.0]
    >>> frames["trunk"][0, [0, 2], 3].round(3).tolist()  # the mid-hip point above it
    [0.5, 0.859]
    """
    time, st, angles, pivot = _check_sequence(time_s, stance, angles_rad, pivot_m)
    out = {link: np.empty((time.size, 4, 4)) for link in LINKS}
    for side in STANCES:
        sm = gait_model[side]
        for k in np.flatnonzero(st == side):
            for link, placement in zip(LINKS, sm.frame_placements(angles[k], LINKS)):
                out[link][k] = placement
    for placement in out.values():
        placement[:, 0, 3] += pivot[:, 0]
        placement[:, 2, 3] += pivot[:, 1]
    return out


def accumulated_pivots(gait_model: GaitModel, stance: Any, angles_rad: Any) -> np.ndarray:
    """(T, 2) world (x, z) stance pivots of a trajectory without them, starting at (0, 0) [m].

    At each stance switch the new pivot is where the new stance foot's pivot point was in the
    last frame of the old stance (as :func:`gaitlab.synthesis.stance_switch.switch_stance` re-roots the walker).
    """
    st = np.asarray(stance).astype(str)
    _, st, angles = _check_sequence(np.zeros(st.shape[0]), st, angles_rad)
    out = np.zeros((st.size, 2))
    for k in range(1, st.size):
        out[k] = out[k - 1]
        if st[k] != st[k - 1]:
            out[k] += foot_points(gait_model, st[k - 1], angles[k - 1])[f"pivot_{st[k][0]}"]
    return out


@dataclass(frozen=True, eq=False)
class Walk:
    """One gait ready to draw: its (loaded) body, models and link frames."""

    name: str
    body: Body
    model: GaitModel
    time_s: np.ndarray
    stance: np.ndarray
    frames: dict[str, np.ndarray]
    rate_hz: float

    @property
    def n_frames(self) -> int:
        return int(self.time_s.size)


def _loaded_body(body: Body, metadata: Mapping[str, Any]) -> Body:
    """``body`` with the condition named by ``metadata['spec']`` (a synthesized walk's) applied."""
    spec = dict(metadata.get("spec") or {})
    name = spec.pop("condition", "normal")
    known = {
        cls.name: cls
        for cls in (getattr(loads, n) for n in loads.__all__)
        if isinstance(cls, type) and issubclass(cls, loads.Condition)
    }
    if name not in known:
        raise ViewerError(
            f"metadata spec names condition {name!r}, which gaitlab.loads does not define "
            f"(known: {', '.join(sorted(known))})"
        )
    try:
        return known[name](**spec).apply(body)
    except TypeError as exc:
        raise ViewerError(f"metadata spec of condition {name!r} does not fit it: {exc}") from exc


def _as_walk(sequence: Any, body: Body | None, what: str) -> Walk:
    if not isinstance(sequence, (Synthesis, Trajectory)):
        raise ViewerError(f"expected {what} to be a Trajectory or a Synthesis, got {type(sequence).__name__}")
    if sequence.time_s.size < 2:
        raise TrajectoryError(f"{what} has {sequence.time_s.size} frame(s); playback needs at least 2")
    body = _loaded_body(build_body(75.0, 1.75) if body is None else body, sequence.metadata)
    model = GaitModel.from_body(body)
    if isinstance(sequence, Synthesis):
        pivot = sequence.pivot_m
    else:
        pivot = accumulated_pivots(model, sequence.stance, sequence.angles_rad)
    frames = frames_world(model, sequence.time_s, sequence.stance, sequence.angles_rad, pivot)
    spec = sequence.metadata.get("spec") or {}
    name = str(spec.get("condition") or sequence.metadata.get("source") or what)
    rate = float(1.0 / np.median(np.diff(sequence.time_s)))
    return Walk(name, body, model, np.asarray(sequence.time_s), np.asarray(sequence.stance), frames, rate)


def walks_of(
    sequence: Any, body: Body | None, compare: Any, compare_body: Body | None
) -> tuple[Walk, Walk | None]:
    walk = _as_walk(sequence, body, "the walk")
    other = None if compare is None else _as_walk(compare, compare_body or body, "compare")
    return walk, other


def proximal_offsets(model: GaitModel) -> dict[str, dict[str, np.ndarray]]:
    """stance → link → its anatomical proximal joint in its Pinocchio frame [m].

    A stance leg's frames sit at their distal joints, a swing leg's at their proximal ones;
    drawing every segment about its proximal joint keeps its geometry across stance switches.
    """
    out: dict[str, dict[str, np.ndarray]] = {}
    for side in STANCES:
        sm = model[side]
        zero = np.zeros(sm.n_coordinates)
        limbs = [link for link in LINKS if link != "trunk"]
        frames = dict(zip(LINKS, sm.frame_placements(zero, LINKS)))
        joints = sm.joint_placements(zero, [f"{_PROXIMAL_JOINT[segment_kind(k)]}_{k[-1]}" for k in limbs])
        out[side] = {"trunk": np.zeros(3)}
        for link, joint in zip(limbs, joints):
            # at q = 0 every frame is aligned with the world, so world offsets are local ones
            offset = joint[:3, 3] - frames[link][:3, 3]
            offset[1] = 0.0  # the stance hip joint sits mid-pelvis; the thigh frame has its y
            out[side][link] = offset
    return out
