"""URDF of the humanoid, generated from the same :class:`~morphwalk.body.model.HumanoidModel` as the MJCF.

placo (and pinocchio under it) reads robots as URDF, and its humanoid tools look up three frames by
name: ``trunk``, ``left_foot`` and ``right_foot``. The tree here is the MJCF's
(:mod:`morphwalk.body.mjcf`) with the same link frames, masses, centres of mass, box inertias, joint
axes and limits::

    trunk (the pelvis) -> torso, head, left_arm, right_arm        (fixed joints)
    trunk -> {side}_hip_yaw_link -> {side}_hip_roll_link -> {side}_thigh -> {side}_shank
          -> {side}_ankle_pitch_link -> {side}_foot_link -> {side}_foot (the sole frame, fixed)

The ``{side}_foot`` frame sits at the centre of the sole's bottom face, as placo expects of a foot
frame (z up, x forward). Only the standard library is used.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable

import numpy as np

from morphwalk.body.model import LEG_JOINT_NAMES, LEG_LINK_NAMES, SIDES, HumanoidModel, LinkSpec, default_humanoid

#: The frames placo's ``HumanoidRobot`` needs.
PLACO_FRAMES: tuple[str, str, str] = ("trunk", "left_foot", "right_foot")
_AXES = ("1 0 0", "0 1 0", "0 0 1")
#: Joint velocity bound written into the URDF [rad/s] (placo reads it; the LIPM comparison never uses it).
JOINT_VELOCITY_RAD_S = 10.0


def _num(value: float) -> str:
    text = repr(float(value))
    return "0" if text in ("0.0", "-0.0") else text


def _vec(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _link(robot: ET.Element, name: str, spec: LinkSpec | None, com: Iterable[float] = (0.0, 0.0, 0.0)) -> None:
    link = ET.SubElement(robot, "link", name=name)
    if spec is None:                                  # a massless frame
        return
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_vec(com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_num(spec.mass))
    ixx, iyy, izz = spec.inertia_diagonal
    ET.SubElement(inertial, "inertia", ixx=_num(ixx), iyy=_num(iyy), izz=_num(izz), ixy="0", ixz="0", iyz="0")


def _fixed(robot: ET.Element, parent: str, child: str, xyz: Iterable[float]) -> None:
    joint = ET.SubElement(robot, "joint", name=f"{parent}_to_{child}", type="fixed")
    ET.SubElement(joint, "origin", xyz=_vec(xyz), rpy="0 0 0")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)


def humanoid_urdf(model: HumanoidModel | None = None, name: str = "morphwalk_humanoid") -> str:
    """The URDF text of ``model`` (default: :func:`~morphwalk.body.model.default_humanoid`).

    Args:
        model: The humanoid.
        name: The robot's name in the URDF.

    Returns:
        The URDF document as a string (XML declaration included).
    """
    m = model if model is not None else default_humanoid()
    robot = ET.Element("robot", name=name)
    pelvis = m.upper_bodies[0]
    _link(robot, "trunk", pelvis.link, np.add(pelvis.position_in_pelvis, pelvis.link.com_in_link))
    for body in m.upper_bodies[1:]:
        _link(robot, body.link.name, body.link, body.link.com_in_link)
        _fixed(robot, "trunk", body.link.name, body.position_in_pelvis)
    for side in SIDES:
        geometry = m.leg_geometry(side)
        limits = m.joint_limits(side)
        parent = "trunk"
        for i, (joint_name, link_name) in enumerate(zip(LEG_JOINT_NAMES, LEG_LINK_NAMES, strict=True)):
            child = f"{side}_{link_name}" if link_name != "foot" else f"{side}_foot_link"
            _link(robot, child, m.leg_links[i], geometry.link_coms[i])
            joint = ET.SubElement(robot, "joint", name=f"{side}_{joint_name}", type="revolute")
            ET.SubElement(joint, "origin", xyz=_vec(geometry.joint_offsets[i]), rpy="0 0 0")
            ET.SubElement(joint, "parent", link=parent)
            ET.SubElement(joint, "child", link=child)
            ET.SubElement(joint, "axis", xyz=_AXES[int(geometry.axis_index[i])])
            ET.SubElement(joint, "limit", lower=_num(limits[i, 0]), upper=_num(limits[i, 1]),
                          effort=_num(m.leg_joints[i].torque_limit), velocity=_num(JOINT_VELOCITY_RAD_S))
            parent = child
        _link(robot, f"{side}_foot", None)
        _fixed(robot, parent, f"{side}_foot", geometry.sole_in_ankle)
    ET.indent(robot, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
