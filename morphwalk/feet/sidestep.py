"""Where the feet go when the path slides sideways (side-steps, beyond the paper).

A lateral speed ``v_w`` shifts the path sideways; the lateral oscillator of (29), written relative
to the moving path, is unchanged, so its desired ZMP swings ``±d̄`` about a line that keeps moving.
A sole, however, stands still while it carries the ZMP. Two corrections follow from the gait
(``docs/sidestep.md`` has the derivation):

* **lead** — a foot carries the ZMP, on average, a quarter period ``T/4`` after it lands (it lands
  while the other foot still supports, then the ZMP swings over to it and back), so its track is
  the path where the path will be then: the tracks are shifted by ``v_w T/4``;
* **width** — the two feet are used half a period apart, so the path moves ``v_w T/2`` between
  them: with tracks ``±l/2`` the trailing foot would land ``v_w T/2`` too close (the soles would
  overlap at 0.1 m/s). The track distance is widened to ``l + |v_w| T/2``, so the stance width
  alternates between ``l`` (after the trailing foot lands) and ``l + |v_w| T`` (after the leading
  foot lands) — the feet never come closer than the nominal distance ``l``.

With ``v_w = 0`` both corrections vanish exactly (the paper's landing rule, bit for bit).
"""

from __future__ import annotations

from morphwalk._xp import Real

#: A foot carries the ZMP, on average, this fraction of the lateral period after it lands.
LEAD_FRACTION = 0.25


def sidestep_track(delta_w: Real, lateral_speed: Real, *, foot_distance: Real,
                   lateral_period_s: Real) -> tuple[Real, Real]:
    """Path offset and foot distance the landing rule (39)–(42) uses while side-stepping.

    Args:
        delta_w: Offset of the path from the COM (left > 0) [m].
        lateral_speed: Applied lateral speed of the path ``v_w`` (left > 0) [m/s].
        foot_distance: Nominal distance ``l`` between the feet centres [m].
        lateral_period_s: Period ``T = 2π/(ζ√q_w)`` of the lateral limit cycle (two steps) [s].

    Returns:
        ``(Δw + v_w T/4, l + |v_w| T/2)`` [m, m].
    """
    return (delta_w + lateral_speed * (LEAD_FRACTION * lateral_period_s),
            foot_distance + abs(lateral_speed) * (0.5 * lateral_period_s))


def stance_widths(lateral_speed: float, *, foot_distance: float, lateral_period_s: float) -> tuple[float, float]:
    """Narrow and wide stance widths of a steady side-step ``(l, l + |v_w| T)`` [m]."""
    return foot_distance, foot_distance + abs(lateral_speed) * lateral_period_s


def max_sidestep_speed(*, foot_distance: float, max_step_width: float, lateral_period_s: float) -> float:
    """Largest lateral speed the reach box allows: the wide stance ``l + |v_w| T <= max_step_width`` [m/s]."""
    return (max_step_width - foot_distance) / lateral_period_s
