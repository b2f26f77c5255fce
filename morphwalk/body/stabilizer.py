"""The stabiliser the paper leaves to future work: state estimation and COM command shaping.

The point-mass controller assumes that the ZMP it asks for is the ZMP the robot gets. A humanoid
with position-controlled joints does not quite obey: its servos lag behind their targets (about
15 ms here), sag under the weight (1–3 mm of COM), the legs' own masses swing, feet land a little
off, and pushes move the body without the controller knowing. The stabiliser closes the gap in the
controller's own state, so that the dynamics-morphing law, the landing rule and the capture-point
fall check act on the real robot (see ``docs/physics.md`` for the measurements behind each piece):

1. **COM state blend.** Before each ``Simulator.step()`` the point-mass state moves a fraction
   ``blend`` of the way to the measured COM position and velocity (MuJoCo's subtree COM of the pelvis
   and its velocity, low-passed with ``measurement_filter_s``)::

       x̂ ← x̂ + blend · (x_measured + b − x̂)          (same for y; ẋ, ẏ without b)

   a complementary filter with time constant ``dt / blend`` (100 ms for ``blend = 0.01`` at 1 ms).
   After a push the measured velocity reaches the controller, which steps to recover. ``blend = 0``
   plays the plan open loop (it fell in Simulation A); 0.005 and 0.02 were less robust than 0.01.

2. **Bias.** ``b`` is the steady offset point mass − measured COM, low-passed with ``bias_time_s``.
   Without it the blend turns a steady offset ``e`` into a drift of the plan of ``blend/dt · e``
   (1.2 mm made stepping in place wander 2 cm/s backwards and walking lose a third of its speed).

3. **Lead.** The COM target of the whole-body IK is the planned COM ``lead_s`` ahead along the
   planned velocity, ``x_command = x̂ + lead_s · ẋ̂``, which cancels the servo lag.

4. **Footholds.** A foot that the controller has on the ground and that touches moves a fraction
   ``foot_blend`` per control period toward the measured sole position (x, y), so the controller
   plans from where the feet really are (done in :func:`~morphwalk.body.physics.run_physics`).

5. **DCM feedback.** The COM command also moves by ``k_dcm · (ξ̂ − ξ_measured)`` (plus an optional
   ``k_i · ∫(x̂ − x_measured) dt``, off by default), with ``ξ = x + ẋ/ζ`` the divergent component of
   motion (capture point), clipped to ``max_correction_m``: if the real DCM lags the plan's, the COM
   target is pushed further ahead so the servos accelerate the body before the divergence
   (``e^{ζt}``) makes the error grow. ``k_dcm = 0.5`` lowered the COM and ZMP differences a little
   and raised the pushes survived from 0.35 to 0.5 m/s in every direction tried.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morphwalk.errors import require_in_ranges


@dataclass(frozen=True)
class Stabilizer:
    """Gains of the physics-mode stabiliser (see the module docstring).

    Attributes:
        blend: Fraction of the measured COM state mixed into the point-mass state each control period
            (0: open loop, 1: measured state), dimensionless.
        dcm_gain: ``k_dcm``, gain from the DCM error to the COM command, dimensionless.
        integral_gain: ``k_i``, gain of the integral of the COM position error in [1/s].
        max_correction_m: Largest horizontal correction of the COM command in [m].
        lead_s: Servo lag compensated by commanding the COM ``lead_s`` ahead along the planned
            velocity, in [s].
        bias_time_s: Time constant in [s] of the estimate of the steady offset between the point
            mass and the measured COM, which the blend leaves out (0: no bias estimate).
        foot_blend: Fraction of the measured sole pose mixed each control period into the pose of a
            foot that the controller has on the ground and that touches (0: never), dimensionless.
        measurement_filter_s: Time constant of the first-order low-pass filter on the measured COM
            state used by the blend and the DCM feedback in [s] (0: no filter); the contact impacts
            make the raw velocity noisy.
    """

    blend: float = 0.01
    dcm_gain: float = 0.5
    integral_gain: float = 0.0
    max_correction_m: float = 0.02  # [m]
    measurement_filter_s: float = 0.01  # [s]
    foot_blend: float = 0.05
    lead_s: float = 0.015  # [s]
    bias_time_s: float = 1.0  # [s]

    def __post_init__(self) -> None:
        require_in_ranges(self, "stabilizer", (("blend", 0.0, 1.0), ("dcm_gain", 0.0, 20.0),
                                               ("integral_gain", 0.0, 100.0), ("max_correction_m", 0.0, 0.2),
                                               ("measurement_filter_s", 0.0, 1.0), ("foot_blend", 0.0, 1.0),
                                               ("lead_s", 0.0, 0.2), ("bias_time_s", 0.0, 100.0)))

    @classmethod
    def off(cls) -> Stabilizer:
        """Open-loop playback: no estimation, no feedback."""
        return cls(blend=0.0, dcm_gain=0.0, integral_gain=0.0, foot_blend=0.0, lead_s=0.0, bias_time_s=0.0)


class StabilizerState:
    """The stabiliser's memory (measurement filter, bias, integral) and its operations.

    Per control period: :meth:`filter` the measurement, :meth:`estimate` the state fed to the
    point-mass controller, then :meth:`command` the COM target of the whole-body IK.

    Args:
        gains: The :class:`Stabilizer` gains.
        zeta: LIPM constant ``ζ = sqrt(g/z)`` in [1/s].
        dt: Control period in [s].
    """

    def __init__(self, gains: Stabilizer, zeta: float, dt: float) -> None:
        self.gains = gains
        self.zeta = zeta
        self.dt = dt
        self.integral_x = 0.0  # ∫ (x̂ − x_measured) dt [m s]
        self.integral_y = 0.0
        self.correction = (0.0, 0.0)
        self._filtered: tuple[float, float, float, float] | None = None
        self.bias_x = 0.0  # steady offset point mass − measured COM [m]
        self.bias_y = 0.0
        self._bias_rate = 0.0 if gains.bias_time_s <= 0.0 else min(1.0, dt / gains.bias_time_s)
        self._alpha = 1.0 if gains.measurement_filter_s <= 0.0 else min(1.0, dt / gains.measurement_filter_s)

    def filter(self, measured: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        """Low-pass the measured COM state ``(x, y, vx, vy)`` (first order, ``measurement_filter_s``)."""
        if self._filtered is None:
            self._filtered = measured
        else:
            a = self._alpha
            self._filtered = tuple(f + a * (m - f) for f, m in zip(self._filtered, measured, strict=True))  # type: ignore[assignment]
        return self._filtered

    def estimate(self, predicted: tuple[float, float, float, float], measured: tuple[float, float, float, float]
                 ) -> tuple[float, float, float, float]:
        """The blended COM state ``(x, y, vx, vy)`` in [m, m, m/s, m/s] fed to the point-mass controller."""
        b = self.gains.blend
        px, py, pvx, pvy = predicted
        mx, my, mvx, mvy = measured
        if self._bias_rate > 0.0:
            self.bias_x += self._bias_rate * ((px - mx) - self.bias_x)
            self.bias_y += self._bias_rate * ((py - my) - self.bias_y)
            mx, my = mx + self.bias_x, my + self.bias_y
        return px + b * (mx - px), py + b * (my - py), pvx + b * (mvx - pvx), pvy + b * (mvy - pvy)

    def command(self, planned: tuple[float, float, float, float], measured: tuple[float, float, float, float]
                ) -> tuple[float, float]:
        """The COM target (x, y) in [m] for the whole-body IK.

        Args:
            planned: The point-mass COM state ``(x, y, vx, vy)`` for the end of this control period.
            measured: The measured COM state, same form (filtered by :meth:`filter`).
        """
        g = self.gains
        px, py, pvx, pvy = planned
        mx, my, mvx, mvy = measured
        self.integral_x += (px - mx) * self.dt
        self.integral_y += (py - my) * self.dt
        if g.integral_gain > 0.0:  # anti-windup: the integral alone never exceeds the clip
            limit = g.max_correction_m / g.integral_gain
            self.integral_x = min(max(self.integral_x, -limit), limit)
            self.integral_y = min(max(self.integral_y, -limit), limit)
        cx = g.dcm_gain * ((px - mx) + (pvx - mvx) / self.zeta) + g.integral_gain * self.integral_x
        cy = g.dcm_gain * ((py - my) + (pvy - mvy) / self.zeta) + g.integral_gain * self.integral_y
        norm = math.hypot(cx, cy)
        if norm > g.max_correction_m:
            cx, cy = cx * g.max_correction_m / norm, cy * g.max_correction_m / norm
        self.correction = (cx, cy)
        return px + g.lead_s * pvx + cx, py + g.lead_s * pvy + cy
