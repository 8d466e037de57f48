"""The fake autopilot's control in each mode, as pure functions of the vehicle's state.

Lateral: a bank (or turn-rate) command for the point-mass model and the NAV_CONTROLLER_OUTPUT
figures that go with it, for the autopilot's own loiter and heading hold and for a command
given from outside. Vertical: the altitude target the model climbs to and the throttle
reported, from the altitude target or an attitude setpoint's pitch / thrust.

The autopilot's own navigation asks for the bank that gives its lateral acceleration with
the airframe's turn efficiency taken into account, as an autopilot tuned to its airframe
would; a bank commanded from outside is flown as given and meets the full efficiency loss.
The laws themselves are in sitl/nav.py and the core. No clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import PointNE
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.model import AircraftState, Command, ModelParams, bank_for_accel
from sitl.nav import heading_hold_bank, loiter_lateral_accel
from sitl.params import Tuning
from sitl.personality import Personality
from sitl.vehicle_values import AttitudeSetpoint, HeadingHold, NavOutput

CRUISE_THROTTLE = 0.5
"""Throttle [0..1] that holds the cruise airspeed in level flight."""
THROTTLE_CLIMB_M_S = 3.5
"""Climb (or sink) [m/s] per unit of throttle away from cruise; throttle 0 sinks at 3.5 m/s."""


def autopilot_bank(accel_m_s2: float, tuning: Tuning) -> float:
    """Bank [rad] the autopilot's own navigation asks for to get ``accel_m_s2`` (+ right): it
    knows its airframe's turn efficiency (an external bank command does not get this)."""
    return bank_for_accel(accel_m_s2 / tuning.turn_efficiency, tuning.bank_limit_rad)


def external(command: Command, state: AircraftState, course_rad: float) -> tuple[Command, NavOutput]:
    """A command from outside (or wings level), flown as given, and what NAV_CONTROLLER_OUTPUT says."""
    bank = command.bank_rad if command.bank_rad is not None else state.bank_rad
    return command, NavOutput(bank_rad=bank, desired_course_rad=course_rad, target_bearing_rad=course_rad)


def heading_hold(state: AircraftState, tuning: Tuning, hold: HeadingHold,
                 personality: Personality) -> tuple[Command, NavOutput]:
    """GUIDED_CHANGE_HEADING: bank toward the held course (or heading) within its acceleration
    limit, with the personality's gain. ArduPlane (ModeGuided::update) asks for GUIDED_P times
    the course error, limited to atan(param3 / g) and the roll limit, and knows nothing of the
    turn efficiency: with the bank lag this P loop is slow and lightly damped, and a course
    re-sent by a path-following law makes it weave (AUTOPILOTS.md)."""
    current = state.course_rad(tuning.wind) if hold.use_course else state.heading_rad
    error = wrap_pi(hold.target_rad - current)
    accel = hold.accel_limit_m_s2
    if personality.heading_knows_efficiency:
        accel /= tuning.turn_efficiency
    bank = heading_hold_bank(error, accel, tuning.bank_limit_rad, gain=personality.heading_gain)
    return external(Command(bank_rad=bank), state, hold.target_rad)


def loiter(state: AircraftState, tuning: Tuning, centre: PointNE, clockwise: bool) -> tuple[Command, NavOutput]:
    """Loiter around ``centre`` at the tuned radius (LOITER, CIRCLE, RTL, GUIDED without a setpoint)."""
    vn, ve = state.ground_velocity(tuning.wind)
    gains = L1Params(period_s=tuning.l1_period_s, damping=tuning.l1_damping, xtrack_i_gain=0.02,
                     wp_radius_m=tuning.acceptance_radius_m, bank_limit_rad=tuning.bank_limit_rad)
    radius = tuning.loiter_radius_m
    accel = loiter_lateral_accel(state.north_m, state.east_m, vn, ve, centre.north_m, centre.east_m,
                                 radius, clockwise, gains)
    bank = autopilot_bank(accel, tuning)
    dn, de = centre.north_m - state.north_m, centre.east_m - state.east_m
    dist = math.hypot(dn, de)
    nav = NavOutput(bank_rad=bank, desired_course_rad=state.course_rad(tuning.wind),
                    target_bearing_rad=math.atan2(de, dn), target_dist_m=dist, xtrack_m=dist - radius)
    return Command(bank_rad=bank), nav


def vertical(state: AircraftState, *, armed: bool, attitude: AttitudeSetpoint | None, alt_target_m: float,
             airspeed_target_m_s: float) -> tuple[float, float]:
    """Altitude target [m above home] for the model and the throttle [0..1] being used.

    Disarmed: throttle 0 and a sink. An attitude setpoint's thrust sets the throttle and the
    climb that goes with it; its pitch sets the climb at cruise throttle. Otherwise the
    altitude target, with the throttle an autopilot would show for the climb and speed error.
    """
    tau = ModelParams().alt_tau_s
    here = state.alt_m
    if not armed:
        return here - THROTTLE_CLIMB_M_S * tau, 0.0
    if attitude is not None and attitude.thrust is not None:
        climb = (attitude.thrust - CRUISE_THROTTLE) / CRUISE_THROTTLE * THROTTLE_CLIMB_M_S
        return here + climb * tau, attitude.thrust
    if attitude is not None and attitude.pitch_rad is not None:
        return here + state.airspeed_m_s * math.sin(attitude.pitch_rad) * tau, CRUISE_THROTTLE
    throttle = CRUISE_THROTTLE + 0.1 * state.climb_rate_m_s + 0.05 * (airspeed_target_m_s - state.airspeed_m_s)
    return alt_target_m, min(max(throttle, 0.0), 1.0)
