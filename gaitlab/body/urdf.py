"""URDF writing and reading with yourdfpy (chain → **urdf** → model).

The only module that imports yourdfpy. Numbers are rounded to 12 significant digits so that a
regenerated file is byte-identical to the committed one (``tests/test_urdf.py``).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from gaitlab.body.anthropometry import Body, build_body
from gaitlab.body.chain import ChainSpec, stance_chain
from gaitlab.errors import ModelError
from gaitlab.files import write_atomic
from gaitlab.joints import STANCES, Stance

__all__ = [
    "DEFAULT_BODY",
    "chain_to_urdf_string",
    "default_urdf_paths",
    "urdf_string",
    "write_default_urdfs",
    "write_urdf",
]

#: The body of the committed URDFs in ``urdf/``: 75 kg, 1.75 m, Winter table.
DEFAULT_BODY = {"mass_kg": 75.0, "height_m": 1.75, "table": "winter"}
_JOINT_LIMIT_RAD = np.pi
_TRANSLATION_LIMIT_M = 1000.0


def _r(x: float) -> float:
    return float(f"{x:.12g}") + 0.0  # + 0.0 turns -0.0 into 0.0


def _origin(xyz: tuple[float, ...]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = [_r(v) for v in xyz]
    return m


def _limit(yd: Any, kind: str) -> Any:
    bound = _JOINT_LIMIT_RAD if kind == "revolute" else _TRANSLATION_LIMIT_M
    return yd.Limit(effort=1e4, velocity=100.0, lower=-bound, upper=bound)


def chain_to_urdf_string(spec: ChainSpec) -> str:
    """The chain as URDF XML, written by yourdfpy.

    The text is a pure function of the (frozen) spec and writing it costs milliseconds, so the
    last few are kept: models of the same body (a cohort, repeated syntheses) reuse them.
    """
    try:
        return _cached_urdf(spec)
    except TypeError:  # a spec holding something unhashable
        return _write_urdf(spec)


@lru_cache(maxsize=16)
def _cached_urdf(spec: ChainSpec) -> str:
    return _write_urdf(spec)


def _write_urdf(spec: ChainSpec) -> str:
    import yourdfpy as yd

    materials: dict[tuple[float, ...], str] = {}
    links = [yd.Link(name=spec.root, visuals=[], collisions=[])]
    for link in spec.links:
        visuals = []
        for k, v in enumerate(link.visuals):
            if v.kind == "box":
                geom = yd.Geometry(box=yd.Box(size=np.array([_r(s) for s in v.size])))
            else:
                geom = yd.Geometry(cylinder=yd.Cylinder(radius=_r(v.size[0]), length=_r(v.size[1])))
            mat_name = materials.setdefault(v.rgba, f"material_{len(materials)}")
            visuals.append(
                yd.Visual(
                    name=f"{link.name}_visual_{k}",
                    origin=_origin(v.origin_m),
                    geometry=geom,
                    material=yd.Material(name=mat_name, color=yd.Color(rgba=np.array(v.rgba))),
                )
            )
        inertia = np.array([[_r(x) for x in row] for row in link.inertia_kgm2])
        inertial = (
            yd.Inertial(origin=_origin(link.com_m), mass=_r(link.mass_kg), inertia=inertia)
            if link.mass_kg > 0
            else None  # the massless links of a sliding root
        )
        links.append(yd.Link(name=link.name, inertial=inertial, visuals=visuals, collisions=[]))
    joints = [
        yd.Joint(
            name=j.name,
            type=j.kind,
            parent=j.parent,
            child=j.child,
            origin=_origin(j.origin_m),
            axis=np.array(j.axis, dtype=float),
            limit=_limit(yd, j.kind),
        )
        for j in spec.joints
    ]
    robot = yd.Robot(name=spec.name, links=links, joints=joints, materials=[], transmission=[], gazebo=[])
    try:
        urdf = yd.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
        xml = urdf.write_xml_string()
    except Exception as exc:  # yourdfpy raises a zoo of types
        raise ModelError(f"yourdfpy could not write chain {spec.name!r}: {exc}") from exc
    from lxml import etree  # yourdfpy's own XML backend

    tree = etree.fromstring(xml if isinstance(xml, bytes) else str(xml).encode())
    return etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="utf-8").decode()


def urdf_string(body: Body, stance: Stance) -> str:
    """URDF XML of ``body`` rooted at the ``stance`` foot."""
    return chain_to_urdf_string(stance_chain(body, stance))


def write_urdf(body: Body, stance: Stance, path: str | os.PathLike[str]) -> Path:
    """Write the ``stance`` chain of ``body`` to ``path`` atomically; returns the path."""
    return write_atomic(path, urdf_string(body, stance))


def default_urdf_paths(directory: str | os.PathLike[str]) -> dict[Stance, Path]:
    """File names of the committed default-body URDFs in ``directory``."""
    return {s: Path(directory) / f"gaitlab_default_{s}_stance.urdf" for s in STANCES}


def write_default_urdfs(directory: str | os.PathLike[str]) -> dict[Stance, Path]:
    """Regenerate the default body's URDFs (:data:`DEFAULT_BODY`) into ``directory``."""
    body = build_body(**DEFAULT_BODY)  # type: ignore[arg-type]
    return {s: write_urdf(body, s, p) for s, p in default_urdf_paths(directory).items()}
