"""How a mission's items become legs and when the legs end: the settings the sequencer
(carrot_mav.core.sequencer), its line rules (carrot_mav.core.switching) and leg generation
(carrot_mav.core.legs, through ``LegDefaults``) read. The config builds them
(carrot_mav.files.config); this module owns only the values. Pure data: no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True, slots=True)
class SequencerSettings:
    """How items become legs (no defaults: the config gives them).

    acceptance_radius_m: default waypoint acceptance radius [m], > 0
    loiter_radius_m: radius of loiters given radius 0 and of the final orbit [m], > 0
    turn_anticipation: end line legs r tan(dchi/2) early, r = V^2 / (g tan(bank))
    bank_limit_rad: bank used for the anticipation radius [rad]
    cruise_speed_m_s: speed used for the anticipation radius before any speed change [m/s]
    max_jump_repeats: cap on DO_JUMP repeats (None = as the mission says, -1 forever)
    alt_tolerance_m: LOITER_TO_ALT is done within this of its altitude [m]
    orbit_entry_anticipation: end a line that leads into an orbit (its loiter, RTL's orbit,
        the final orbit round its end) within r + rho of the centre, rho = V^2 / (g tan(bank)),
        so that the orbit law turns onto the circle instead of meeting it head-on
    loiter_exit_alignment: once a loiter's exit condition is met, stay on the circle until
        the aircraft is rho / r (radians, at most pi/2) short of the point where the next
        line (which starts at the centre) leaves the circle, then switch: a fillet onto the
        line instead of a cut back through the circle to its centre
    anticipation_max_turn_rad: turn anticipation uses at most this turn angle in
        r tan(turn / 2) (sharper turns overshoot a little instead of a long fillet) [rad]
    anticipation_wind: with a wind estimate (``update(..., wind_m_s=)``), the anticipation
        distance of the turn flown at the bank limit through that wind (a trochoid: the
        air-frame arc at the airspeed setpoint plus the drift), instead of r tan(turn / 2)
        from the present ground speed; the same in calm air
    anticipation_lead_s: start anticipated turns this much earlier, in seconds of the
        present ground speed (the time the aircraft takes to roll into the turn) [s]
    hand_over_landing: True for the companion, which hands the landing (DO_LAND_START,
        NAV_LAND) to the autopilot; False flies it as the autopilot does (the offline lab, the
        fake vehicle's AUTO): a role, not a config key (the config builds False)
    """

    acceptance_radius_m: float
    loiter_radius_m: float
    turn_anticipation: bool
    bank_limit_rad: float
    cruise_speed_m_s: float
    max_jump_repeats: int | None
    alt_tolerance_m: float
    orbit_entry_anticipation: bool
    loiter_exit_alignment: bool
    anticipation_max_turn_rad: float
    anticipation_wind: bool
    anticipation_lead_s: float
    hand_over_landing: bool
