"""COM-ZMP model (linear inverted pendulum), eqs. (1)(2), integrated in closed form.

``ẍ = ζ²(x − x_Z) + f_x/m``. With the ZMP and the force held over a step ``dt`` the motion is
``x − x_E = A cosh ζt + B sinh ζt`` about the effective ZMP ``x_E = x_Z − f/(m ζ²)``, so the result
does not depend on ``dt``.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class LipmStep(NamedTuple):
    """Coefficients of the closed-form step over ``dt`` for a given ζ.

    Attributes:
        cosh: cosh(ζ dt).
        sinh_over_zeta: sinh(ζ dt)/ζ [s].
        zeta_sinh: ζ sinh(ζ dt) [1/s].
        zeta2: ζ² [1/s²].
    """

    cosh: float
    sinh_over_zeta: float
    zeta_sinh: float
    zeta2: float


def lipm_step_coefficients(zeta: float, dt: float) -> LipmStep:
    """Precompute the closed-form coefficients for ζ [1/s] and ``dt`` [s]."""
    ch, sh = math.cosh(zeta * dt), math.sinh(zeta * dt)
    return LipmStep(ch, sh / zeta, zeta * sh, zeta * zeta)


def lipm_advance(position: float, velocity: float, zmp: float, accel_external: float,
                 step: LipmStep) -> tuple[float, float]:
    """Advance one axis of the LIPM by one step with the ZMP and external acceleration held.

    Args:
        position: COM position [m].
        velocity: COM velocity [m/s].
        zmp: ZMP position [m].
        accel_external: External force over mass ``f/m`` [m/s²].
        step: Coefficients from :func:`lipm_step_coefficients`.

    Returns:
        ``(position, velocity)`` after the step.
    """
    offset = position - (zmp - accel_external / step.zeta2)
    new_offset = offset * step.cosh + velocity * step.sinh_over_zeta
    new_velocity = offset * step.zeta_sinh + velocity * step.cosh
    return position + (new_offset - offset), new_velocity


def lipm_solution(position0: float, velocity0: float, zmp: float, zeta: float, t: float) -> tuple[float, float]:
    """Exact LIPM state at time ``t`` [s] for a constant ZMP (no external force)."""
    offset = position0 - zmp
    ch, sh = math.cosh(zeta * t), math.sinh(zeta * t)
    return zmp + offset * ch + velocity0 / zeta * sh, offset * zeta * sh + velocity0 * ch
