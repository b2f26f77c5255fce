"""Bad input gives a clear morphwalk error naming the parameter, the value and the valid range."""

import math

import pytest

import morphwalk as mw
from morphwalk.errors import CommandError, MorphwalkError, ParameterError


@pytest.mark.parametrize(("section", "field", "value", "message"), [
    (mw.ControllerParameters, "q_u", -0.5, r"controller\.q_u = -0\.5 is out of range: must be in \[0, 100\]"),
    (mw.ControllerParameters, "q_w", 0.0, r"controller\.q_w = 0 is out of range: must be in \(0, 100\]"),
    (mw.ControllerParameters, "com_height_m", 0.0, r"controller\.com_height_m = 0 m is out of range: must be in "
                                                   r"\[0\.01, 10\] m"),
    (mw.ControllerParameters, "com_height_m", -0.26, r"controller\.com_height_m = -0\.26 m is out of range"),
    (mw.ControllerParameters, "k", float("nan"), r"controller\.k = nan is not a number"),
    (mw.ControllerParameters, "dbar_m", "0.05", r"controller\.dbar_m = '0\.05' must be a number"),
    (mw.RobotParameters, "sole_width_m", -0.07, r"robot\.sole_width_m = -0\.07 m is out of range"),
    (mw.CommandLimits, "max_acceleration_m_s2", 0.0, r"limits\.max_acceleration_m_s2 = 0 m/s\^2 is out of range"),
    (mw.SimulationParameters, "dt_s", 0.5, r"simulation\.dt_s = 0\.5 s is out of range: must be in \(0, 0\.02\] s"),
    (mw.SimulationParameters, "log_every", 1.5, r"simulation\.log_every = 1\.5 must be a whole number"),
    (mw.SimulationParameters, "constrain_zmp", 1, r"simulation\.constrain_zmp = 1 must be true or false"),
])
def test_bad_parameters(section, field, value, message):
    with pytest.raises(ParameterError, match=message):
        section(**{field: value})


def test_cross_field_check():
    with pytest.raises(ParameterError, match=r"robot\.min_step_width_m = 0\.05 m is out of range: must be >= "
                                             r"robot\.sole_width_m = 0\.072 m"):
        mw.RobotParameters(min_step_width_m=0.05)


def test_unknown_override_and_section():
    with pytest.raises(ParameterError, match=r"unknown parameter 'controller\.qw'"):
        mw.Parameters().with_overrides({"controller.qw": 1.0})
    with pytest.raises(ParameterError, match=r"unknown parameter section 'gains'"):
        mw.Parameters.from_dict({"gains": {}})


@pytest.mark.parametrize("kwargs", [{"speed": math.nan}, {"curvature": math.inf}, {"yaw_rate": "fast"},
                                    {"lateral_speed": math.nan}])
def test_nan_in_a_command(kwargs):
    with pytest.raises(CommandError, match=r"command\.\w+ = .* must be"):
        mw.Command(**kwargs)


def test_nan_from_a_command_callback_is_refused_when_it_arrives():
    """A callback producing NaN fails with a CommandError at that time, not a NaN trajectory."""
    def source(t, sim):
        return mw.Command(speed=0.1 if t < 1.0 else float("nan"))

    sim = mw.Simulator(commands=source)
    with pytest.raises(CommandError, match=r"command\.speed = nan must be finite"):
        sim.run(3.0)
    assert 0.99 <= sim.time_s <= 1.001


def test_callback_returning_garbage():
    sim = mw.Simulator(commands=lambda t, s: (0.1, 0.0))
    with pytest.raises(CommandError, match="not a Command"):
        sim.run(0.1)


def test_curvature_that_would_reach_the_arc_centre():
    """|κ| l >= 1 − margin would drive 1 + κΔw to 0: refused with the bound in the message."""
    with pytest.raises(CommandError, match=r"command curvature κ = 20 1/m is out of range: \|κ\| must be <= "
                                           r"\(1 - limits\.curvature_margin\)/robot\.foot_distance_m"):
        mw.simulate(1.0, mw.Command(speed=0.1, curvature=20.0))


def test_schedule_errors():
    with pytest.raises(CommandError, match="times must not decrease"):
        mw.CommandSchedule([(1.0, mw.Command()), (0.5, mw.Command())])
    with pytest.raises(CommandError, match="must be a finite number >= 0 s"):
        mw.CommandSchedule([(math.nan, mw.Command())])


def test_bad_run_arguments():
    with pytest.raises(ParameterError, match="duration_s"):
        mw.Simulator().run(-1.0)
    with pytest.raises(ParameterError, match="initial_pose must be finite"):
        mw.Simulator(initial_pose=(0.0, math.nan, 0.0))
    with pytest.raises(ParameterError, match=r"push\.duration_s = 0 s is out of range"):
        mw.Push(1.0, 0.0, 10.0, 0.0)


def test_all_errors_share_one_base():
    for cls in (ParameterError, CommandError, mw.GeometryError, mw.ScenarioError, mw.MissingExtraError):
        assert issubclass(cls, MorphwalkError)


def test_estimated_state_and_foothold_hooks():
    """The hooks a measured robot uses: finite COM state only; footholds only for feet on the ground."""
    sim = mw.Simulator(commands=mw.Command(step=True))
    sim.set_estimated_state(0.01, -0.002, 0.0, 0.05)
    assert (sim.com_x, sim.com_y, sim.com_vx, sim.com_vy) == (0.01, -0.002, 0.0, 0.05)
    with pytest.raises(ParameterError, match="must be finite"):
        sim.set_estimated_state(0.0, math.nan, 0.0, 0.0)
    sim.set_foothold("left", 0.001, 0.051)
    assert (sim.feet.left.x, sim.feet.left.y) == (0.001, 0.051)
    with pytest.raises(ParameterError, match="side must be 'left' or 'right'"):
        sim.set_foothold("middle", 0.0, 0.0)
    while sim.feet.kicking is None:
        sim.step()
    with pytest.raises(ParameterError, match="is not on the ground"):
        sim.set_foothold(sim.feet.kicking.side, 0.0, 0.0)
