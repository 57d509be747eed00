"""MJCF written straight from a :class:`~gaitlab.body.chain.ChainSpec` (no URDF, no Pinocchio).

Shared by the second-engine test and the forward-dynamics benchmark; MuJoCo itself is only
imported by its users.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from gaitlab.body.chain import ChainSpec
from gaitlab.body.model import GRAVITY_MPS2


def _vec(values: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(repr(float(x)) for x in values)


def chain_to_mjcf(spec: ChainSpec, timestep_s: float | None = None, integrator: str | None = None) -> str:
    """MJCF of a chain: bodies nested by the joint tree, one hinge at each body's origin."""
    links = {link.name: link for link in spec.links}
    children: dict[str, list] = {}
    for joint in spec.joints:
        children.setdefault(joint.parent, []).append(joint)
    root = ET.Element("mujoco", model=spec.name)
    option = {"gravity": _vec((0.0, 0.0, -GRAVITY_MPS2))}
    if timestep_s is not None:
        option["timestep"] = repr(float(timestep_s))
    if integrator is not None:
        option["integrator"] = integrator
    ET.SubElement(root, "option", **option)
    world = ET.SubElement(root, "worldbody")

    def add(parent_el: ET.Element, parent_name: str) -> None:
        for joint in children.get(parent_name, []):
            link = links[joint.child]
            body = ET.SubElement(parent_el, "body", name=link.name, pos=_vec(joint.origin_m))
            i = np.asarray(link.inertia_kgm2)
            full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
            ET.SubElement(
                body, "inertial", pos=_vec(link.com_m), mass=repr(link.mass_kg), fullinertia=_vec(full)
            )
            ET.SubElement(
                body,
                "joint",
                name=joint.name,
                type="hinge",
                axis=_vec(joint.axis),
                pos="0 0 0",
                damping="0",
                armature="0",
                frictionloss="0",
                limited="false",
            )
            add(body, link.name)

    add(world, spec.root)
    return ET.tostring(root, encoding="unicode")
