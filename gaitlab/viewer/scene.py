"""The meshcat scene of one or two walks (link placements → **meshcat commands** → page or server).

:func:`build_scene` draws :class:`~gaitlab.viewer.world.Walk` values into a meshcat visualizer
whose window is a :class:`_Recorder`, so the scene is a list of lowered meshcat commands,
the animation last, that :mod:`gaitlab.viewer.export` writes into a page and
:mod:`gaitlab.viewer.live` sends to a server (as :class:`Lowered`). Drawn: each segment's
box and cylinder visuals about its proximal joint, loads as spheres at their point masses, an
optional ground-reaction arrow, the floor, an optional second walk as a ghost or beside the
first, and the camera; every frame of the walk is an animation key at the walk's own rate.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitlab.body.anthropometry import LINKS
from gaitlab.body.chain import stance_chain
from gaitlab.errors import ShapeError
from gaitlab.viewer.base import ViewerError, import_meshcat
from gaitlab.viewer.world import Walk, proximal_offsets

#: Ground-reaction arrow length per newton [m/N]: body weight (~750 N) draws ~0.75 m.
GRF_SCALE_M_PER_N = 1e-3
#: Lateral offset of a side-by-side comparison figure [m] (+y: the walker's left, away from the camera).
SIDE_BY_SIDE_M = 0.9
_GHOST_RGBA = (0.25, 0.55, 0.95, 0.35)
_SIDE_RGBA = (0.95, 0.6, 0.25, 1.0)


def _translation(xyz: Sequence[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = xyz
    return m


def _rotation_x(angle: float) -> np.ndarray:
    m = np.eye(4)
    c, s = np.cos(angle), np.sin(angle)
    m[1:3, 1:3] = [[c, -s], [s, c]]
    return m


def _rotation_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _quaternion(r: np.ndarray) -> list[float]:
    """(x, y, z, w) of the rotation matrix ``r`` (3, 3): Shepperd's method, the branch on the
    largest of the trace and the diagonal (as Eigen chooses, so the same sign)."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    q = np.empty(4)
    if trace > 0:
        t = np.sqrt(trace + 1.0)
        q[3] = 0.5 * t
        t = 0.5 / t
        q[0], q[1], q[2] = (r[2, 1] - r[1, 2]) * t, (r[0, 2] - r[2, 0]) * t, (r[1, 0] - r[0, 1]) * t
        return q.tolist()
    i = 1 if r[1, 1] > r[0, 0] else 0
    i = 2 if r[2, 2] > r[i, i] else i
    j, k = (i + 1) % 3, (i + 2) % 3
    t = np.sqrt(r[i, i] - r[j, j] - r[k, k] + 1.0)
    q[i] = 0.5 * t
    t = 0.5 / t
    q[3] = (r[k, j] - r[j, k]) * t
    q[j] = (r[j, i] + r[i, j]) * t
    q[k] = (r[k, i] + r[i, k]) * t
    return q.tolist()


def _colour(rgba: Sequence[float]) -> int:
    r, g, b = (int(round(255 * c)) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


class _Recorder:
    """A meshcat window that keeps the lowered commands instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        self.commands.append(command.lower())


class Lowered:
    """A recorded command, sendable again through a live meshcat window."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        return self.data


def _track(anim: Any, path: Any, fps: float, keys: list[float], name: str, jstype: str, values: list) -> None:
    mc = import_meshcat()
    clip = anim.clips.setdefault(path, mc.animation.AnimationClip(fps=fps))
    clip.tracks[name] = mc.animation.AnimationTrack(name, jstype, keys, values)


def _draw_walker(vis: Any, anim: Any, walk: Walk, root: str, rgba: tuple | None) -> None:
    """Segments and loads under ``root``; one animated node per link at its proximal joint."""
    mc = import_meshcat()
    geometry = mc.geometry
    offsets = proximal_offsets(walk.model)
    spec = {link.name: link for link in stance_chain(walk.body, "right").links}
    keys = ((walk.time_s - walk.time_s[0]) * walk.rate_hz).tolist()
    for link in LINKS:
        node = vis[f"{root}/{link}"]
        for i, visual in enumerate(spec[link].visuals):
            colour = visual.rgba if rgba is None else rgba
            material = geometry.MeshPhongMaterial(color=_colour(colour), opacity=float(colour[3]))
            local = _translation(np.asarray(visual.origin_m) - offsets["right"][link])
            if visual.kind == "box":
                shape = geometry.Box([float(x) for x in visual.size])
            else:  # URDF cylinders run along z, three.js ones along y
                radius, length = visual.size
                shape = geometry.Cylinder(float(length), float(radius))
                local = local @ _rotation_x(np.pi / 2)
            node[f"visual{i}"].set_object(shape, material)
            node[f"visual{i}"].set_transform(local)
        for i, pm in enumerate(pm for pm in walk.body.point_masses if pm.link == link):
            radius = float(np.clip((3 * pm.mass_kg / (4 * np.pi * 1000.0)) ** (1 / 3), 0.04, 0.2))
            colour = (0.55, 0.25, 0.2, 1.0) if rgba is None else rgba
            material = geometry.MeshPhongMaterial(color=_colour(colour), opacity=float(colour[3]))
            node[f"load{i}"].set_object(geometry.Sphere(radius), material)
            node[f"load{i}"].set_transform(_translation((pm.position_m[0], 0.0, pm.position_m[1])))
        shift = np.array([offsets[str(s)][link] for s in walk.stance])
        placement = walk.frames[link]
        position = placement[:, :3, 3] + np.einsum("tij,tj->ti", placement[:, :3, :3], shift)
        quats = [_quaternion(r) for r in placement[:, :3, :3]]
        _track(anim, node.path, walk.rate_hz, keys, "position", "vector3", position.tolist())
        _track(anim, node.path, walk.rate_hz, keys, "quaternion", "quaternion", quats)


def _draw_grf(vis: Any, anim: Any, walk: Walk, grf: Any) -> None:
    """A cylinder from the centre of pressure along the force, :data:`GRF_SCALE_M_PER_N` long per newton."""
    geometry = import_meshcat().geometry
    try:
        force, cop = (np.asarray(a, dtype=float) for a in grf)
    except (TypeError, ValueError) as exc:
        raise ViewerError("grf must be a pair (force_n (T, 2), cop_m (T, 2)) of world (x, z) arrays") from exc
    for what, a in (("grf force", force), ("grf centre of pressure", cop)):
        if a.shape != (walk.n_frames, 2):
            raise ShapeError(what, f"(T, 2) with T = {walk.n_frames}", a.shape)
    length = np.maximum(np.hypot(force[:, 0], force[:, 1]) * GRF_SCALE_M_PER_N, 1e-4)
    pitch = np.arctan2(force[:, 0], force[:, 1])  # rotation about +y taking +z onto the force
    # beside the walker on the camera's side (-y): drawn under the stance foot the leg hides it
    side_y = np.full(walk.n_frames, -walk.body.hip_half_width_m - 0.12)
    position = np.column_stack([cop[:, 0], side_y, cop[:, 1]])
    # three.js cylinders run along y: turn y onto z (about x), then pitch about y
    quats = []
    for p in pitch:
        quats.append(_quaternion(_rotation_y(float(p)) @ _rotation_x(np.pi / 2)[:3, :3]))
    scale = np.column_stack([np.ones_like(length), length, np.ones_like(length)])
    material = geometry.MeshPhongMaterial(color=0x2CA02C)
    vis["grf/shaft"].set_object(geometry.Cylinder(1.0, 0.015), material)
    vis["grf/shaft"].set_transform(_translation((0.0, 0.5, 0.0)))
    keys = ((walk.time_s - walk.time_s[0]) * walk.rate_hz).tolist()
    path = vis["grf"].path
    _track(anim, path, walk.rate_hz, keys, "position", "vector3", position.tolist())
    _track(anim, path, walk.rate_hz, keys, "quaternion", "quaternion", quats)
    _track(anim, path, walk.rate_hz, keys, "scale", "vector3", scale.tolist())


def _draw_floor(vis: Any, xs: tuple[float, float], ys: tuple[float, float], z: float) -> None:
    """A thin box whose top is at ``z`` [m], with grid lines every 0.5 m so motion reads."""
    geometry = import_meshcat().geometry
    (x0, x1), (y0, y1) = xs, ys
    vis["floor"].set_object(
        geometry.Box([x1 - x0, y1 - y0, 0.01]), geometry.MeshPhongMaterial(color=0xD9D6CF)
    )
    vis["floor"].set_transform(_translation((0.5 * (x0 + x1), 0.5 * (y0 + y1), z - 0.005)))
    segments = [((x, y0), (x, y1)) for x in np.arange(x0, x1 + 1e-9, 0.5)]
    segments += [((x0, y), (x1, y)) for y in np.arange(y0, y1 + 1e-9, 0.5)]
    points = np.array([[*p, z + 0.001] for seg in segments for p in seg], dtype=np.float32).T
    vis["floor_grid"].set_object(
        geometry.LineSegments(geometry.PointsGeometry(points), geometry.LineBasicMaterial(color=0x8C8A84))
    )


def build_scene(
    walk: Walk, other: Walk | None, *, ghost: bool, grf: Any, follow: bool, loop: bool
) -> list[dict[str, Any]]:
    """The meshcat commands of the whole scene, the animation last."""
    mc = import_meshcat()
    recorder = _Recorder()
    vis = mc.visualizer.Visualizer(window=recorder)
    anim = mc.animation.Animation(default_framerate=walk.rate_hz)
    _draw_walker(vis, anim, walk, "walker", None)
    side = other is not None and not ghost
    if other is not None:
        _draw_walker(vis, anim, other, "compare", _GHOST_RGBA if ghost else _SIDE_RGBA)
        vis["compare"].set_transform(_translation((0.0, SIDE_BY_SIDE_M if side else 0.0, 0.0)))
    if grf is not None:
        _draw_grf(vis, anim, walk, grf)
    # the floor under the stance foot's flat sole: the stance foot's frame sits at its pivot
    sole_z = np.array([walk.frames[f"foot_{s[0]}"][k, 2, 3] for k, s in enumerate(walk.stance)])
    sole_z -= walk.body.ground_pivot_height_m
    floor_z = float(sole_z[0])
    trunk_x = np.concatenate([w.frames["trunk"][:, 0, 3] for w in (walk, other) if w is not None])
    x0, x1 = np.floor(trunk_x.min()) - 1.5, np.ceil(trunk_x.max()) + 1.5
    centre_y = SIDE_BY_SIDE_M / 2 if side else 0.0
    _draw_floor(vis, (x0, x1), (-1.0, 1.0 + 2 * centre_y), floor_z)
    if np.ptp(sole_z) > 5e-3:  # more than the few mm by which landed heel strikes scatter
        # a walk whose stance pivots drift in height (heel strikes at the reference's times land
        # the new foot above or below the old floor): the floor steps with the stance foot
        # instead of the walker sinking through it
        keys = ((walk.time_s - walk.time_s[0]) * walk.rate_hz).tolist()
        drop = sole_z - floor_z
        centre = np.column_stack([np.full_like(drop, 0.5 * (x0 + x1)), np.full_like(drop, centre_y)])
        box = np.column_stack([centre, floor_z - 0.005 + drop])
        grid = np.column_stack([np.zeros((drop.size, 2)), drop])
        _track(anim, vis["floor"].path, walk.rate_hz, keys, "position", "vector3", box.tolist())
        _track(anim, vis["floor_grid"].path, walk.rate_hz, keys, "position", "vector3", grid.tolist())
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    # three.js's orbit controls look at the world origin whatever the camera rig does, so the
    # camera stays and the scene slides back under it instead
    look_z = float(np.mean(walk.frames["trunk"][:, 2, 3])) - 0.1  # a little below the hips
    if follow:
        x = walk.frames["trunk"][:, 0, 3]
        width = max(1, int(round(walk.rate_hz)))  # one second: smooth out the step-to-step sway
        padded = np.pad(x, (width // 2, width - 1 - width // 2), mode="edge")
        smooth = np.convolve(padded, np.ones(width) / width, mode="valid")
        keys = ((walk.time_s - walk.time_s[0]) * walk.rate_hz).tolist()
        shift = np.column_stack([-smooth, np.full_like(smooth, -centre_y), np.full_like(smooth, -look_z)])
        _track(anim, vis.path, walk.rate_hz, keys, "position", "vector3", shift.tolist())
        distance = 2.8
    else:
        vis.set_transform(_translation((-0.5 * (x0 + x1), -centre_y, -look_z)))
        distance = max(2.8, 0.7 * (x1 - x0 - 3.0))
    # on the walker's right (-y), looking along +y; the camera's local axes are three.js's y-up ones
    camera = [0.4 + (1.0 if side else 0.0), 0.15, distance + (0.6 if side else 0.0)]
    vis["/Cameras/default/rotated/<object>"].set_property("position", camera)
    vis.set_animation(anim, play=True, repetitions=1_000_000 if loop else 1)
    return recorder.commands
