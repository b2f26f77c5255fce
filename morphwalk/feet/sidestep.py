"""Where the feet go when the path slides sideways (side-steps, beyond the paper).

A lateral speed ``v_w`` shifts the path sideways; the lateral oscillator of (29), written relative
to the moving path, is unchanged, so its desired ZMP swings ``±d̄`` about a line that keeps moving.
A sole, however, stands still while it carries the ZMP. Two corrections follow from the gait
(``docs/sidestep.md`` has the derivation):

* **lead** — a foot lands when the ZMP leaves the inner edge of the other sole, and the ZMP swing
  peaks over it a time ``λT`` later, ``λ = (π − arccos((l − b)/(2d̄)))/(2π)`` (b the sole width;
  0.295 with the defaults, measured 0.294 stepping in place). Its track is the path where the path
  will be then: the tracks are shifted by ``v_w λT``;
* **width** — the two feet are used half a period apart, so the path moves ``v_w T/2`` between
  them: with tracks ``±l/2`` the trailing foot would land ``v_w T/2`` too close (the soles would
  overlap at 0.1 m/s). The track distance is widened to ``l + |v_w| T/2``, so the stance width
  alternates between about ``l`` (after the trailing foot lands) and ``l + |v_w| T`` (after the
  leading foot lands).

With ``v_w = 0`` both corrections vanish exactly (the paper's landing rule, bit for bit).
"""

from __future__ import annotations

import math

from morphwalk._xp import Real


def lead_fraction(*, foot_distance: float, sole_width: float, dbar: float) -> float:
    """Time from a touch-down to the ZMP peak over that foot, as a fraction λ of the lateral period.

    On the limit cycle the ZMP phase point turns at a constant rate on the circle of radius d̄; the
    kicking foot lands when it leaves the support sole's inner edge, at ``l/2 − b/2`` from the path,
    i.e. ``arccos((l − b)/(2d̄))`` after the peak over the support foot; the next peak (over the
    landed foot) comes half a turn after that peak.

    Args:
        foot_distance: Nominal distance ``l`` between the feet centres [m].
        sole_width: Sole width ``b`` [m].
        dbar: ZMP swing amplitude d̄ [m].

    Returns:
        λ in [0.25, 0.5] (0.25 when the inner edges are on the path, 0.5 when they are beyond d̄).
    """
    ratio = (foot_distance - sole_width) / (2.0 * dbar)
    ratio = min(max(ratio, 0.0), 1.0)
    return (math.pi - math.acos(ratio)) / (2.0 * math.pi)


def sidestep_track(delta_w: Real, lateral_speed: Real, *, foot_distance: Real, lateral_period_s: Real,
                   lead: Real) -> tuple[Real, Real]:
    """Path offset and foot distance the landing rule (39)–(42) uses while side-stepping.

    Args:
        delta_w: Offset of the path from the COM (left > 0) [m].
        lateral_speed: Applied lateral speed of the path ``v_w`` (left > 0) [m/s].
        foot_distance: Nominal distance ``l`` between the feet centres [m].
        lateral_period_s: Period ``T = 2π/(ζ√q_w)`` of the lateral limit cycle (two steps) [s].
        lead: λ of :func:`lead_fraction`.

    Returns:
        ``(Δw + v_w λT, l + |v_w| T/2)`` [m, m].
    """
    return (delta_w + lateral_speed * (lead * lateral_period_s),
            foot_distance + abs(lateral_speed) * (0.5 * lateral_period_s))


def stance_widths(lateral_speed: float, *, foot_distance: float, lateral_period_s: float) -> tuple[float, float]:
    """Narrow and wide stance widths of a steady side-step ``(l, l + |v_w| T)`` [m]."""
    return foot_distance, foot_distance + abs(lateral_speed) * lateral_period_s


def max_sidestep_speed(*, foot_distance: float, max_step_width: float, sole_width: float, dbar: float,
                       lateral_period_s: float) -> float:
    """Largest lateral speed [m/s] the geometry of the rule allows: the smaller of

    * the reach box: the wide stance ``l + |v_w| T <= max_step_width``;
    * the ZMP swing reaching the sole: at its peak the desired ZMP, ``d̄`` from the path, must pass the
      inner edge of a sole on a track ``l/2 + |v_w| T/4`` from the path, ``d̄ > l/2 + |v_w| T/4 − b/2``.
    """
    reach = (max_step_width - foot_distance) / lateral_period_s
    swing = 4.0 * (dbar - 0.5 * (foot_distance - sole_width)) / lateral_period_s
    return min(reach, swing)
