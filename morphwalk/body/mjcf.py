"""MuJoCo model (MJCF) of the humanoid, generated from the same :class:`HumanoidModel`.

The XML is produced with the standard library only; MuJoCo itself is an optional extra
(``pip install "morphwalk[mujoco]"``) needed only by :func:`load_mujoco_model`.

The body tree is ``world -> pelvis (free joint) -> {torso -> head, left_arm, right_arm} and
{left, right}_hip_yaw_link -> ..._hip_roll_link -> ..._thigh -> ..._shank -> ..._ankle_pitch_link ->
..._foot``, so MuJoCo's subtree COM of ``pelvis`` is the whole-body COM. Every body frame and
inertia matches :mod:`morphwalk.body.kinematics` (frames at the joints, identity orientations at zero
angles, explicit ``<inertial>`` with the box inertias). Only the sole boxes collide (with the
floor); the capsules of the links are visual. Each joint has a position actuator with the model's
gain and its torque limit as ``forcerange``. Each sole has a site at its centre (``left_sole``,
``right_sole``), a box site around the sole for a ``touch`` sensor (``left_sole_touch``) and a
``force`` sensor of the foot's interaction with the ankle link (``left_ankle_force``); ``com`` and
``com_velocity`` are the whole-body COM and its velocity (subtree of the pelvis). A keyframe
``walking`` holds the walking posture with matching controls.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from morphwalk.errors import require_extra

from .kinematics import quaternion_from_rotation
from .model import LEG_JOINT_NAMES, LEG_LINK_NAMES, SIDES, HumanoidModel, LinkSpec, default_humanoid
from .whole_body import Posture, walking_posture

GRAVITY = 9.80665  # [m/s²], as in the point-mass core
_AXES = ("1 0 0", "0 1 0", "0 0 1")
_CAPSULE_RADIUS = 0.015  # [m] visual radius of thigh and shank


def _num(value: float) -> str:
    """Shortest text that reads back as exactly ``value`` (keeps the MJCF bit-exact)."""
    text = repr(float(value))
    return "0" if text in ("0.0", "-0.0") else text


def _vec(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _inertial(parent: ET.Element, link: LinkSpec, com: np.ndarray) -> None:
    ET.SubElement(parent, "inertial", pos=_vec(com), mass=_num(link.mass), diaginertia=_vec(link.inertia_diagonal))


def _box_geom(parent: ET.Element, name: str, link: LinkSpec, com: np.ndarray, rgba: str) -> None:
    ET.SubElement(parent, "geom", name=name, type="box", pos=_vec(com), size=_vec(np.multiply(link.box_size, 0.5)),
                  rgba=rgba, **{"class": "visual"})


def _add_leg(pelvis: ET.Element, model: HumanoidModel, side: str) -> None:
    geometry = model.leg_geometry(side)
    limits = model.joint_limits(side)
    parent = pelvis
    for i, (joint_name, link_name) in enumerate(zip(LEG_JOINT_NAMES, LEG_LINK_NAMES, strict=True)):
        body = ET.SubElement(parent, "body", name=f"{side}_{link_name}", pos=_vec(geometry.joint_offsets[i]))
        ET.SubElement(body, "joint", name=f"{side}_{joint_name}", type="hinge", axis=_AXES[geometry.axis_index[i]],
                      range=_vec(limits[i]))
        _inertial(body, model.leg_links[i], geometry.link_coms[i])
        parent = body
        if link_name in ("thigh", "shank"):
            length = model.thigh_length if link_name == "thigh" else model.shank_length
            ET.SubElement(body, "geom", name=f"{side}_{link_name}_capsule", type="capsule",
                          fromto=_vec([0.0, 0.0, 0.0, 0.0, 0.0, -length]), size=_num(_CAPSULE_RADIUS),
                          **{"class": "visual"})
        elif link_name != "foot":
            _box_geom(body, f"{side}_{link_name}_box", model.leg_links[i], geometry.link_coms[i], "0.3 0.3 0.35 1")
    foot = parent
    sole_center = geometry.sole_in_ankle
    half_thickness = 0.5 * model.sole_thickness
    ET.SubElement(foot, "geom", name=f"{side}_sole", type="box",
                  pos=_vec(sole_center + np.array([0.0, 0.0, half_thickness])),
                  size=_vec([0.5 * model.sole_length, 0.5 * model.sole_width, half_thickness]), **{"class": "sole"})
    ET.SubElement(foot, "geom", name=f"{side}_ankle_capsule", type="capsule",
                  fromto=_vec([0.0, 0.0, 0.0, *(sole_center + np.array([0.0, 0.0, model.sole_thickness]))]),
                  size=_num(0.6 * _CAPSULE_RADIUS), **{"class": "visual"})
    ET.SubElement(foot, "site", name=f"{side}_sole", type="sphere", pos=_vec(sole_center), size="0.004")
    # Touch zone: the sole box grown by 2 mm on every side, so that contacts at its faces count.
    margin = 0.002  # [m]
    ET.SubElement(foot, "site", name=f"{side}_sole_touch_zone", type="box",
                  pos=_vec(sole_center + np.array([0.0, 0.0, half_thickness])),
                  size=_vec([0.5 * model.sole_length + margin, 0.5 * model.sole_width + margin,
                             half_thickness + margin]), rgba="0 0.6 0 0.15")


def humanoid_mjcf(model: HumanoidModel | None = None, *, timestep: float = 0.001,
                  initial_posture: Posture | None = None) -> str:
    """MJCF XML of the humanoid.

    Args:
        model: The humanoid; None for :func:`~morphwalk.body.model.default_humanoid`.
        timestep: Simulation time step in [s].
        initial_posture: Posture of the keyframe ``walking`` and of the pelvis body's initial position;
            None for the walking posture (soles on the floor).

    Returns:
        The XML text, loadable with ``mujoco.MjModel.from_xml_string``.
    """
    model = default_humanoid() if model is None else model
    posture = walking_posture(model) if initial_posture is None else initial_posture
    root = ET.Element("mujoco", model="morphwalk_humanoid")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="false")
    ET.SubElement(root, "option", timestep=_num(timestep), gravity=_vec([0.0, 0.0, -GRAVITY]),
                  integrator="implicitfast", cone="elliptic")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", damping=_num(model.joint_damping), armature=_num(model.joint_armature))
    ET.SubElement(default, "position", kp=_num(model.position_gain))
    visual = ET.SubElement(default, "default", **{"class": "visual"})
    ET.SubElement(visual, "geom", contype="0", conaffinity="0", group="1", rgba="0.55 0.6 0.7 1")
    sole = ET.SubElement(default, "default", **{"class": "sole"})
    ET.SubElement(sole, "geom", contype="1", conaffinity="1", condim="3", friction="1.0 0.005 0.0001",
                  rgba="0.2 0.2 0.25 1")

    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", width="256", height="256",
                  rgb1="0.85 0.85 0.85", rgb2="0.7 0.7 0.7")
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8")

    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", name="sun", pos="0 0 3", dir="0 0 -1", directional="true")
    ET.SubElement(world, "geom", name="floor", type="plane", size="0 0 0.05", material="grid",
                  contype="1", conaffinity="1")
    pelvis = ET.SubElement(world, "body", name="pelvis", pos=_vec(posture.pelvis_pose.position),
                           quat=_vec(quaternion_from_rotation(posture.pelvis_pose.rotation)))
    ET.SubElement(pelvis, "freejoint", name="root")
    ET.SubElement(pelvis, "camera", name="track", mode="trackcom", pos="0.9 -0.9 0.25", xyaxes="1 1 0 -0.2 0.2 1")
    pelvis_spec = model.upper_bodies[0]
    _inertial(pelvis, pelvis_spec.link, np.asarray(pelvis_spec.link.com_in_link))
    _box_geom(pelvis, "pelvis_box", pelvis_spec.link, np.asarray(pelvis_spec.link.com_in_link), "0.3 0.3 0.35 1")
    for spec in model.upper_bodies[1:]:
        body = ET.SubElement(pelvis, "body", name=spec.link.name, pos=_vec(spec.position_in_pelvis))
        _inertial(body, spec.link, np.asarray(spec.link.com_in_link))
        _box_geom(body, f"{spec.link.name}_box", spec.link, np.asarray(spec.link.com_in_link), "0.55 0.6 0.7 1")
    for side in SIDES:
        _add_leg(pelvis, model, side)

    actuators = ET.SubElement(root, "actuator")
    torque_limits = model.torque_limits()
    for side in SIDES:
        limits = model.joint_limits(side)
        for i, joint_name in enumerate(LEG_JOINT_NAMES):
            ET.SubElement(actuators, "position", name=f"{side}_{joint_name}", joint=f"{side}_{joint_name}",
                          ctrlrange=_vec(limits[i]), forcerange=_vec([-torque_limits[i], torque_limits[i]]))

    sensors = ET.SubElement(root, "sensor")
    ET.SubElement(sensors, "subtreecom", name="com", body="pelvis")
    ET.SubElement(sensors, "subtreelinvel", name="com_velocity", body="pelvis")
    for side in SIDES:
        ET.SubElement(sensors, "touch", name=f"{side}_sole_touch", site=f"{side}_sole_touch_zone")
        ET.SubElement(sensors, "force", name=f"{side}_ankle_force", site=f"{side}_sole")
        ET.SubElement(sensors, "framepos", name=f"{side}_sole_position", objtype="site", objname=f"{side}_sole")

    keyframes = ET.SubElement(root, "keyframe")
    ET.SubElement(keyframes, "key", name="walking", qpos=_vec(mujoco_qpos(posture)), ctrl=_vec(posture.joint_angles))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def mujoco_qpos(posture: Posture) -> np.ndarray:
    """MuJoCo ``qpos`` of a posture for :func:`humanoid_mjcf`'s model, shape (19,).

    Layout: pelvis position [m] (3), pelvis quaternion (w, x, y, z) (4), left leg joints [rad] (6),
    right leg joints [rad] (6).
    """
    return np.concatenate([posture.pelvis_pose.position, quaternion_from_rotation(posture.pelvis_pose.rotation),
                           posture.left_leg_joint_angles, posture.right_leg_joint_angles])


def write_mjcf(path: str | os.PathLike[str], model: HumanoidModel | None = None, *, timestep: float = 0.001,
               initial_posture: Posture | None = None) -> Path:
    """Write :func:`humanoid_mjcf` to ``path`` and return the path.

    Args:
        path: File to write (``.xml``).
        model: The humanoid; None for the default one.
        timestep: Simulation time step in [s].
        initial_posture: Posture of the keyframe ``walking``; None for the walking posture.
    """
    target = Path(path)
    target.write_text(humanoid_mjcf(model, timestep=timestep, initial_posture=initial_posture), encoding="utf-8")
    return target


def load_mujoco_model(model: HumanoidModel | None = None, *, timestep: float = 0.001,
                      initial_posture: Posture | None = None) -> Any:
    """Compile the humanoid into a ``mujoco.MjModel`` (needs the ``mujoco`` extra).

    Args:
        model: The humanoid; None for the default one.
        timestep: Simulation time step in [s].
        initial_posture: Posture of the keyframe ``walking``; None for the walking posture.

    Returns:
        The compiled ``mujoco.MjModel``.

    Raises:
        MissingExtraError: MuJoCo is not installed.
    """
    mujoco = require_extra("mujoco", "mujoco")
    return mujoco.MjModel.from_xml_string(humanoid_mjcf(model, timestep=timestep, initial_posture=initial_posture))
