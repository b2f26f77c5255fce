"""From morphwalk's commands to placo's footstep commands, and the step timing matched to ours.

placo's repetitive footstep planner takes one displacement per step ``(dx, dy, dθ)``: each new foot is
placed ``(dx, dy)`` from the opposite foot's neutral place, in that foot's frame, and turned by ``dθ``.
Over a step period ``T`` (single plus double support) the robot therefore advances ``dx``, side-steps
``dy`` and turns ``dθ``; a first-person command ``(v, κ)`` (or ``(v, v_w, ω)``) maps onto

    dx = v T,    dy = v_w T,    dθ = (κ v + ω) T

so a steady plan has the commanded speed ``dx/T``, turn rate ``dθ/T`` and curvature ``dθ/dx = κ``.
A given path is followed the way a footstep-planner user would: each replan aims the next steps at a
point a lookahead distance ahead on the path (pure pursuit, ``κ = 2 sin α / d``).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

from morphwalk.errors import ParameterError
from morphwalk.parameters import Parameters


class StepCommand(NamedTuple):
    """One step's displacement for placo's repetitive planner.

    Attributes:
        dx: Forward displacement per step [m].
        dy: Lateral displacement per step [m] (> 0 to the left).
        dtheta: Turn per step [rad] (> 0 to the left).
    """

    dx: float
    dy: float
    dtheta: float


class StepTiming(NamedTuple):
    """Durations of one step for placo.

    Attributes:
        single_support_s: Single support (swing) duration [s].
        double_support_s: Double support duration [s].
    """

    single_support_s: float
    double_support_s: float

    @property
    def step_period_s(self) -> float:
        """One step, single plus double support [s]."""
        return self.single_support_s + self.double_support_s


def step_command(speed_m_s: float, curvature_1_m: float, step_period_s: float, *, yaw_rate_rad_s: float = 0.0,
                 lateral_speed_m_s: float = 0.0) -> StepCommand:
    """The per-step displacement that realises a first-person command over one step.

    Args:
        speed_m_s: Speed along the path v [m/s].
        curvature_1_m: Path curvature κ [1/m] (> 0 turns left).
        step_period_s: Step period T [s] (> 0).
        yaw_rate_rad_s: Turning on the spot ω [rad/s], added to κ v.
        lateral_speed_m_s: Side-step speed v_w [m/s].

    Returns:
        ``(v T, v_w T, (κ v + ω) T)``.
    """
    if not (math.isfinite(step_period_s) and step_period_s > 0.0):
        raise ParameterError(f"step_period_s = {step_period_s!r} s is out of range: must be > 0 s")
    return StepCommand(speed_m_s * step_period_s, lateral_speed_m_s * step_period_s,
                       (curvature_1_m * speed_m_s + yaw_rate_rad_s) * step_period_s)


def pursuit_curvature(x: float, y: float, heading: float, target_x: float, target_y: float) -> float:
    """Curvature [1/m] of the arc from the pose ``(x, y, heading)`` [m, m, rad] through a target point [m].

    ``κ = 2 sin α / d`` with ``d`` the distance to the target and ``α`` its bearing from the heading
    (pure pursuit); 0 when the target coincides with the pose.
    """
    dx, dy = target_x - x, target_y - y
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return 0.0
    alpha = math.atan2(dy, dx) - heading
    return 2.0 * math.sin(alpha) / d


@functools.lru_cache(maxsize=8)
def matched_timing(parameters: Parameters | None = None) -> StepTiming:
    """Single and double support durations of morphwalk's own gait, for placo.

    morphwalk's step period is half the lateral limit cycle, ``π/(ζ√q_w)`` (0.418 s by default); how it
    splits into swing and double support emerges from the ZMP phase. This runs morphwalk walking
    straight at 0.2 m/s and takes the median swing (lift-off to touch-down) as the single support and
    the rest of the period as the double support, so both controllers step at the same rhythm.
    """
    from morphwalk.commands import Command
    from morphwalk.simulator import Simulator

    p = parameters if parameters is not None else Parameters()
    period = 0.5 * p.controller.lateral_period_s
    run = Simulator(p, Command(speed=0.2)).run(6.0, log=False)
    lifts = [e.time_s for e in run.events if e.kind == "lift-off" and e.time_s > 2.0]
    touches = [e.time_s for e in run.events if e.kind == "touch-down" and e.time_s > 2.0]
    swings = sorted(min((t - lo for t in touches if t > lo), default=math.inf) for lo in lifts)
    swings = [s for s in swings if math.isfinite(s)]
    if not swings:
        raise ParameterError("matched_timing: morphwalk did not step in 6 s with these parameters")
    swing = swings[len(swings) // 2]
    return StepTiming(swing, max(period - swing, 0.0))
