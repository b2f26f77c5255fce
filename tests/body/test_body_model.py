"""Tests of morphwalk.body.model: dimensions, masses, inertias, limits and validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from morphwalk.body import HumanoidModel, JointSpec, LinkSpec, default_humanoid, posture_com, walking_posture
from morphwalk.errors import ParameterError


def test_dimensions_are_those_of_mighty() -> None:
    """Legs, soles and the hip spacing have the sizes given in the brief."""
    model = default_humanoid()
    assert model.thigh_length == 0.11 and model.shank_length == 0.11
    assert model.ankle_height == 0.03
    assert (model.sole_length, model.sole_width) == (0.10, 0.072)
    left = model.leg_geometry("left").hip_in_pelvis
    right = model.leg_geometry("right").hip_in_pelvis
    assert left[1] - right[1] == pytest.approx(0.10, abs=1e-15)
    assert model.max_leg_reach == pytest.approx(0.22, abs=1e-15)
    assert model.min_leg_reach == pytest.approx(math.sqrt(2 * 0.11**2 * (1 + math.cos(2.4))), abs=1e-15)


def test_total_mass_is_six_kilograms() -> None:
    """The link masses add up to 6.00 kg: 3.34 kg upper body and 1.33 kg per leg."""
    model = default_humanoid()
    assert model.total_mass == pytest.approx(6.0, abs=1e-12)
    assert model.upper_body_mass == pytest.approx(3.34, abs=1e-12)
    assert model.leg_mass == pytest.approx(1.33, abs=1e-12)


def test_walking_posture_com_is_at_paper_height() -> None:
    """With knees bent 1.2 rad and soles flat the COM is 0.25995 m above the floor (paper: 0.26 m)."""
    model = default_humanoid()
    posture = walking_posture(model)
    com = posture_com(model, posture)
    assert com[2] == pytest.approx(0.26, abs=1e-4)
    assert com[2] == pytest.approx(0.259953, abs=1e-6)
    assert com[1] == pytest.approx(0.0, abs=1e-15)  # left-right symmetric
    assert 0.0 < com[0] < 0.01  # bent knees put the COM a few mm in front of the pelvis
    assert posture.pelvis_pose.position[2] == pytest.approx(0.03 + 0.22 * math.cos(0.6), abs=1e-15)


def test_inertias_are_those_of_uniform_boxes() -> None:
    """Each principal moment is m/12 (b² + c²) and satisfies the triangle inequality."""
    link = LinkSpec("thigh", 0.35, (0.0, 0.0, -0.055), (0.045, 0.04, 0.11))
    expected = 0.35 / 12 * np.array([0.04**2 + 0.11**2, 0.045**2 + 0.11**2, 0.045**2 + 0.04**2])
    np.testing.assert_allclose(link.inertia_diagonal, expected, rtol=1e-15)
    model = default_humanoid()
    for spec in (*model.leg_links, *(body.link for body in model.upper_bodies)):
        ixx, iyy, izz = spec.inertia_diagonal
        assert min(ixx, iyy, izz) > 0.0
        assert ixx + iyy >= izz and iyy + izz >= ixx and izz + ixx >= iyy


def test_right_leg_mirrors_left_leg() -> None:
    """Right-leg roll and yaw limits and the y of hip, COMs and sole are mirrored; pitch limits are equal."""
    model = default_humanoid()
    left, right = model.joint_limits("left"), model.joint_limits("right")
    for i in (0, 1, 5):
        np.testing.assert_array_equal(right[i], -left[i][::-1])
    for i in (2, 3, 4):
        np.testing.assert_array_equal(right[i], left[i])
    np.testing.assert_array_equal(model.joint_limits("left")[1], [-0.5, 0.8])
    np.testing.assert_array_equal(model.joint_limits("left")[3], [0.0, 2.4])
    mirror = np.array([1.0, -1.0, 1.0])
    geometry_l, geometry_r = model.leg_geometry("left"), model.leg_geometry("right")
    np.testing.assert_array_equal(geometry_r.hip_in_pelvis, geometry_l.hip_in_pelvis * mirror)
    np.testing.assert_array_equal(geometry_r.link_coms, geometry_l.link_coms * mirror)
    np.testing.assert_array_equal(model.torque_limits(), [2.0, 4.0, 4.0, 6.0, 4.0, 3.0])


def test_derived_arrays_are_read_only() -> None:
    """Cached geometry cannot be changed by accident."""
    geometry = default_humanoid().leg_geometry("left")
    with pytest.raises(ValueError, match="read-only"):
        geometry.hip_in_pelvis[0] = 1.0


def test_bad_parameters_name_the_value() -> None:
    """Invalid numbers raise ParameterError with the parameter, the value and the valid range."""
    with pytest.raises(ParameterError, match=r"^thigh_length = -0.1 must be > 0$"):
        HumanoidModel(thigh_length=-0.1)
    with pytest.raises(ParameterError, match=r"^thigh.mass = 0.0 must be > 0 \[kg\]$"):
        LinkSpec("thigh", 0.0, (0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    with pytest.raises(ParameterError, match=r"^knee limits \[1.0, 0.5\] rad must be finite with lower < upper$"):
        JointSpec("knee", 1.0, 0.5, 6.0)
    joints = list(default_humanoid().leg_joints)
    joints[3] = JointSpec("knee", -0.2, 2.4, 6.0)
    with pytest.raises(ParameterError, match=r"^knee limits \[-0.2, 2.4\] rad must lie in \[0, pi\)"):
        HumanoidModel(leg_joints=tuple(joints))
    with pytest.raises(ParameterError, match=r"^walking_knee_angle = 2.5 rad must be within the knee limits"):
        HumanoidModel(walking_knee_angle=2.5)
    with pytest.raises(ParameterError, match=r"^side = 'middle' is not a leg: expected 'left' or 'right'$"):
        default_humanoid().leg_geometry("middle")


def test_model_is_frozen_and_hashable() -> None:
    """Parameters cannot be changed after construction; equal models compare equal."""
    model = default_humanoid()
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.thigh_length = 0.2  # type: ignore[misc]
    assert model == default_humanoid()
    assert hash(model) == hash(default_humanoid())
