"""Kinematic-tree descriptions, engine-neutral (body → **chain** → urdf → model).

A :class:`ChainSpec` lists links (mass, centre of mass, inertia, simple visuals) and revolute
joints (parent, child, origin, axis) with every frame aligned to the world at q = 0. The
body's two stance chains come from :func:`stance_chain`; tests build other chains (a double
pendulum) and send them down the same URDF → Pinocchio path.

Stance chain topology (s = stance side, w = swing side)::

    floor -ground-> foot_s -ankle_s-> shank_s -knee_s-> thigh_s -hip_s-> trunk
    trunk -hip_w-> thigh_w -knee_w-> shank_w -ankle_w-> foot_w
    trunk -shoulder_r-> upper_arm_r -elbow_r-> forearm_hand_r   (and the same on the left)

Joints of the stance leg are walked from distal to proximal; their axes are reversed so that
every internal coordinate equals its public angle (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import cast

import numpy as np

from gaitlab.body.anthropometry import LINKS, Body
from gaitlab.joints import Stance, other_side

__all__ = [
    "ROOT_TRANSLATIONS",
    "ChainSpec",
    "JointSpec",
    "LinkSpec",
    "Visual",
    "floating_chain",
    "stance_chain",
    "with_translating_root",
]

#: Names of the two prismatic root coordinates (world x, then world z) [m].
ROOT_TRANSLATIONS = ("root_x", "root_z")

_Y = (0.0, 1.0, 0.0)
_NEG_Y = (0.0, -1.0, 0.0)

_Vec3 = tuple[float, float, float]


def _vec3(values: Iterable[float]) -> _Vec3:
    """The three ``values`` (x, y, z) as Python floats."""
    return cast(_Vec3, tuple(float(x) for x in values))


@dataclass(frozen=True)
class Visual:
    """A primitive shape: ``kind`` is ``box`` (size = 3 edges) or ``cylinder`` (radius, length)."""

    kind: str
    size: tuple[float, ...]
    origin_m: tuple[float, float, float]
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.75, 1.0)


@dataclass(frozen=True)
class LinkSpec:
    """A rigid link; ``com_m`` and ``inertia_kgm2`` (3×3 about the CoM) are in the link frame."""

    name: str
    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kgm2: tuple[tuple[float, float, float], ...]
    visuals: tuple[Visual, ...] = ()


@dataclass(frozen=True)
class JointSpec:
    """A 1-DOF joint; ``origin_m`` places the child frame in the parent frame (no rotation).

    ``kind`` is ``revolute`` (body joints) or ``prismatic`` (the translating roots used with
    real data, :func:`with_translating_root`).
    """

    name: str
    parent: str
    child: str
    origin_m: tuple[float, float, float]
    axis: tuple[float, float, float]
    kind: str = "revolute"


@dataclass(frozen=True)
class ChainSpec:
    """A tree of massless root ``root`` and the given links and revolute joints."""

    name: str
    root: str
    links: tuple[LinkSpec, ...]
    joints: tuple[JointSpec, ...]

    @property
    def total_mass_kg(self) -> float:
        return sum(link.mass_kg for link in self.links)


def _inertia(parts: list[tuple[float, np.ndarray, float]]) -> tuple[float, np.ndarray, np.ndarray]:
    """Combine ``(mass, com xyz, sagittal inertia about com)`` parts into one rigid inertia.

    Only I_yy enters sagittal dynamics; the other principal moments are set so the tensor is
    physical (I_xx = I_yy, I_zz = I_yy / 5, i.e. a slender segment), then parallel-axis terms.
    """
    mass = sum(m for m, _, _ in parts)
    com = cast(np.ndarray, sum(m * c for m, c, _ in parts) / mass)  # a sum of (3,) arrays, not 0
    tensor = np.zeros((3, 3))
    for m, c, i_yy in parts:
        d = c - com
        tensor += np.diag([i_yy, i_yy, 0.2 * i_yy]) + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, tensor


def _side_y(body: Body, side: str) -> float:
    return -body.hip_half_width_m if side == "right" else body.hip_half_width_m


def _frames(body: Body, stance: Stance) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """World positions at q = 0 of each link's frame and of its anatomical proximal joint.

    A link's frame sits at the joint to its parent in the chain: the proximal joint for the
    swing leg, arms and trunk, the distal joint for the stance leg (its foot: the pivot).
    """
    s, w = stance[0], other_side(stance)[0]
    seg = body.segments
    ys, yw = _side_y(body, stance), _side_y(body, other_side(stance))
    ankle_s = np.array([0.0, ys, body.ankle_height_m])
    knee_s = ankle_s + [0, 0, seg[f"shank_{s}"].length_m]
    hip_s = knee_s + [0, 0, seg[f"thigh_{s}"].length_m]
    hip_z = hip_s[2]
    proximal = {
        f"foot_{s}": ankle_s,
        f"shank_{s}": knee_s,
        f"thigh_{s}": hip_s,
        "trunk": np.array([0.0, 0.0, hip_z]),
        f"thigh_{w}": np.array([0.0, yw, hip_z]),
    }
    proximal[f"shank_{w}"] = proximal[f"thigh_{w}"] - [0, 0, seg[f"thigh_{w}"].length_m]
    proximal[f"foot_{w}"] = proximal[f"shank_{w}"] - [0, 0, seg[f"shank_{w}"].length_m]
    for side, y in (("r", -body.shoulder_half_width_m), ("l", body.shoulder_half_width_m)):
        proximal[f"upper_arm_{side}"] = np.array([0.0, y, hip_z + body.shoulder_height_m])
        proximal[f"forearm_hand_{side}"] = proximal[f"upper_arm_{side}"] - [
            0,
            0,
            seg[f"upper_arm_{side}"].length_m,
        ]
    frames = dict(proximal)
    frames[f"foot_{s}"] = np.array([body.ground_pivot_m, ys, body.ground_pivot_height_m])
    frames[f"shank_{s}"] = ankle_s
    frames[f"thigh_{s}"] = knee_s
    return frames, proximal


def _visuals(body: Body, link: str, origin: np.ndarray, proximal: np.ndarray) -> tuple[Visual, ...]:
    seg = body.segments[link]
    kind = link.rpartition("_")[0] or link
    h = body.height_m
    rel = proximal - origin
    if link == "trunk":
        depth, width = 0.12 * h, 2 * body.hip_half_width_m + 0.04 * h
        z_top = body.head_top_m
        return (
            Visual(
                "box", (depth, width, z_top), (rel[0], rel[1], rel[2] + 0.5 * z_top), (0.35, 0.45, 0.7, 1.0)
            ),
        )
    if kind == "foot":
        length = body.heel_m + body.toe_m
        cx = rel[0] + 0.5 * (body.toe_m - body.heel_m)
        return (
            Visual(
                "box",
                (length, 0.05 * h, body.ankle_height_m),
                (cx, rel[1], rel[2] - 0.5 * body.ankle_height_m),
                (0.3, 0.3, 0.3, 1.0),
            ),
        )
    radius = {"upper_arm": 0.022, "forearm_hand": 0.018, "thigh": 0.035, "shank": 0.028}[kind] * h
    return (
        Visual(
            "cylinder",
            (radius, seg.length_m),
            (rel[0], rel[1], rel[2] - 0.5 * seg.length_m),
            (0.8, 0.6, 0.5, 1.0),
        ),
    )


def stance_chain(body: Body, stance: Stance) -> ChainSpec:
    """The body as a fixed-base chain rooted at the ``stance`` foot's ground pivot."""
    s, w = stance[0], other_side(stance)[0]
    frames, proximals = _frames(body, stance)
    links = []
    for link in LINKS:
        seg = body.segments[link]
        origin, proximal = frames[link], proximals[link]
        parts = [(seg.mass_kg, proximal + [seg.com_m[0], 0.0, seg.com_m[1]] - origin, seg.inertia_kgm2)]
        for pm in body.point_masses:
            if pm.link == link and pm.mass_kg > 0:
                parts.append((pm.mass_kg, proximal + [pm.position_m[0], 0.0, pm.position_m[1]] - origin, 0.0))
        mass, com, tensor = _inertia(parts)
        links.append(
            LinkSpec(
                name=link,
                mass_kg=mass,
                com_m=_vec3(com),
                inertia_kgm2=tuple(_vec3(row) for row in tensor),
                visuals=_visuals(body, link, origin, proximal),
            )
        )
    # (name, parent, child, axis): reversed stance-leg axes keep q equal to the public angle.
    topology = [
        ("ground", "floor", f"foot_{s}", _Y),
        (f"ankle_{s}", f"foot_{s}", f"shank_{s}", _Y),
        (f"knee_{s}", f"shank_{s}", f"thigh_{s}", _NEG_Y),
        (f"hip_{s}", f"thigh_{s}", "trunk", _Y),
        (f"hip_{w}", "trunk", f"thigh_{w}", _NEG_Y),
        (f"knee_{w}", f"thigh_{w}", f"shank_{w}", _Y),
        (f"ankle_{w}", f"shank_{w}", f"foot_{w}", _NEG_Y),
        ("shoulder_r", "trunk", "upper_arm_r", _NEG_Y),
        ("elbow_r", "upper_arm_r", "forearm_hand_r", _NEG_Y),
        ("shoulder_l", "trunk", "upper_arm_l", _NEG_Y),
        ("elbow_l", "upper_arm_l", "forearm_hand_l", _NEG_Y),
    ]
    # The pivot is the world origin of every stance model.
    root = np.array([body.ground_pivot_m, 0.0, body.ground_pivot_height_m])
    joints = tuple(
        JointSpec(
            name=name,
            parent=parent,
            child=child,
            origin_m=_vec3(frames[child] - (root if parent == "floor" else frames[parent])),
            axis=axis,
        )
        for name, parent, child, axis in topology
    )
    return ChainSpec(name=f"gaitlab_{stance}_stance", root="floor", links=tuple(links), joints=joints)


def with_translating_root(spec: ChainSpec) -> ChainSpec:
    """The chain on a sagittal sliding root: prismatic ``root_x`` then ``root_z`` joints
    (massless links between) carry what used to hang from the fixed root.

    The generalized forces of the two root coordinates are the world-frame force the chain
    needs at its root [N], which with real data is the ground reaction (or its residual).
    """
    first = [j for j in spec.joints if j.parent == spec.root]
    others = [j for j in spec.joints if j.parent != spec.root]
    eye = np.eye(3)
    slide = (
        JointSpec("root_x", spec.root, "root_x_link", (0.0, 0.0, 0.0), tuple(eye[0]), "prismatic"),
        JointSpec("root_z", "root_x_link", "root_z_link", (0.0, 0.0, 0.0), tuple(eye[2]), "prismatic"),
    )
    massless = tuple(
        LinkSpec(name, 0.0, (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3) for name in ("root_x_link", "root_z_link")
    )
    moved = tuple(JointSpec(j.name, "root_z_link", j.child, j.origin_m, j.axis, j.kind) for j in first)
    return ChainSpec(spec.name + "_sliding", spec.root, massless + spec.links, slide + moved + tuple(others))


def floating_chain(body: Body) -> ChainSpec:
    """The body rooted at the trunk: sliding root at the mid-hip point, ``trunk_pitch``, then
    both legs and arms hanging distally (all axes as on the swing side).

    This is the tree for bottom-up inverse dynamics with measured ground reactions: every leg
    joint's torque then comes from the segments below it and the forces on them.
    """
    base = stance_chain(body, "right")
    frames, proximal = _frames(body, "right")
    hip_z = float(frames["trunk"][2])
    links = []
    for link in base.links:
        # Re-express every link about its proximal joint (swing-side frames), in a trunk world
        # frame whose origin is the mid-hip point.
        shift = frames[link.name] - proximal[link.name]
        com = np.array(link.com_m) + shift
        vis = tuple(Visual(v.kind, v.size, _vec3(np.array(v.origin_m) + shift), v.rgba) for v in link.visuals)
        links.append(LinkSpec(link.name, link.mass_kg, _vec3(com), link.inertia_kgm2, vis))
    axes = {"hip": _NEG_Y, "knee": _Y, "ankle": _NEG_Y, "shoulder": _NEG_Y, "elbow": _NEG_Y}
    parent_of = {
        "thigh": "trunk",
        "shank": "thigh",
        "foot": "shank",
        "upper_arm": "trunk",
        "forearm_hand": "upper_arm",
    }
    joint_of = {
        "thigh": "hip",
        "shank": "knee",
        "foot": "ankle",
        "upper_arm": "shoulder",
        "forearm_hand": "elbow",
    }
    joints = [JointSpec("trunk_pitch", "root_z_link", "trunk", (0.0, 0.0, 0.0), _Y)]
    for side in ("r", "l"):
        for kind in ("thigh", "shank", "foot", "upper_arm", "forearm_hand"):
            child = f"{kind}_{side}"
            parent = parent_of[kind] if parent_of[kind] == "trunk" else f"{parent_of[kind]}_{side}"
            origin = proximal[child] - (
                proximal[parent] if parent != "trunk" else np.array([0.0, 0.0, hip_z])
            )
            joints.append(
                JointSpec(
                    f"{joint_of[kind]}_{side}",
                    parent,
                    child,
                    _vec3(origin),
                    axes[joint_of[kind]],
                )
            )
    eye = np.eye(3)
    slide = [
        JointSpec("root_x", "floor", "root_x_link", (0.0, 0.0, 0.0), tuple(eye[0]), "prismatic"),
        JointSpec("root_z", "root_x_link", "root_z_link", (0.0, 0.0, 0.0), tuple(eye[2]), "prismatic"),
    ]
    massless = [LinkSpec(n, 0.0, (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3) for n in ("root_x_link", "root_z_link")]
    return ChainSpec("gaitlab_floating", "floor", tuple(massless + links), tuple(slide + joints))
