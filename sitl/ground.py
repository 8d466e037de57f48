"""The fake vehicle's take-off and landing: simple, ArduPlane-like, enough for a test to see
the wheels leave and touch the ground.

- Take-off (NAV_TAKEOFF in AUTO): on the ground, full throttle along the runway heading (the
  heading when the roll began), accelerating at ``TAKEOFF_ACCEL_M_S2``; at the rotate speed
  (AIRSPEED_MIN) it lifts off and climbs out wings level on that heading to the item's
  altitude (ArduPlane: the take-off is complete once that altitude is reached).
- Landing (the NAV_LAND leg in AUTO, from the previous point to the land point): the
  altitude target follows the straight glide from the height where the leg began down to 0
  at the land point, taken a little ahead (the altitude lag) so the aircraft flies the glide
  itself; the approach is flown at the mean of AIRSPEED_MIN and AIRSPEED_CRUISE; below
  ``FLARE_ALT_M`` (LAND_FLARE_ALT) it flares: throttle off, sinking at ``FLARE_SINK_M_S``
  (TECS_LAND_SINK) until the wheels touch; then it rolls out along its heading, braking at
  ``BRAKE_M_S2``, and disarms once stopped.
- On the ground the wheels hold the aircraft: no wind drift, no turn, no climb.

Frame (DESIGN.md): local north/east metres, altitude above home. Pure: time steps come in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Protocol

from carrot_mav.core.leg import Leg
from carrot_mav.core.mission import MissionItem
from carrot_mav.core.model import AircraftState, Command, Wind
from carrot_mav.core.shapes import Line

TAKEOFF_ACCEL_M_S2 = 3.0
BRAKE_M_S2 = 2.5
FLARE_ALT_M = 3.0
FLARE_SINK_M_S = 0.6
STOPPED_M_S = 0.3


def roll_on_ground(state: AircraftState, accel_m_s2: float, dt_s: float) -> AircraftState:
    """One step on the wheels: along the heading, speed changed by ``accel_m_s2`` (never below 0)."""
    speed = max(0.0, state.airspeed_m_s + accel_m_s2 * dt_s)
    mean = 0.5 * (speed + state.airspeed_m_s)
    return replace(state, north_m=state.north_m + mean * math.cos(state.heading_rad) * dt_s,
                   east_m=state.east_m + mean * math.sin(state.heading_rad) * dt_s, alt_m=0.0,
                   airspeed_m_s=speed, bank_rad=0.0, turn_rate_rad_s=0.0, climb_rate_m_s=0.0)


@dataclass(frozen=True, kw_only=True, slots=True)
class Takeoff:
    """A take-off in progress: item ``seq``, climbing to ``alt_m`` above home on ``heading_rad``."""

    seq: int
    alt_m: float
    heading_rad: float

    def done(self, state: AircraftState) -> bool:
        """The item is complete: the take-off altitude is reached (within a metre)."""
        return state.alt_m >= self.alt_m - 1.0

    def bank_rad(self, state: AircraftState, bank_limit_rad: float) -> float:
        """Wings level on the runway heading: a gentle bank toward it [rad]."""
        error = math.remainder(self.heading_rad - state.heading_rad, 2.0 * math.pi)
        limit = min(bank_limit_rad, math.radians(10.0))
        return min(max(1.5 * error, -limit), limit)


@dataclass(frozen=True, kw_only=True, slots=True)
class Landing:
    """A landing approach along ``line`` (its end is the land point, item ``seq``), gliding
    from ``start_alt_m`` (the height where the approach began) to the ground at the end."""

    seq: int
    line: Line
    start_alt_m: float

    def along_m(self, state: AircraftState) -> float:
        """Distance flown along the approach from its start [m] (beyond the land point: more)."""
        theta = self.line.bearing_rad
        return ((state.north_m - self.line.start.north_m) * math.cos(theta)
                + (state.east_m - self.line.start.east_m) * math.sin(theta))

    def glide_alt_m(self, along_m: float) -> float:
        """The glide path's height above home at ``along_m`` [m]: 0 at the land point and past it."""
        length = max(self.line.length_m, 1.0)
        return max(0.0, self.start_alt_m * (1.0 - along_m / length))

    def flaring(self, state: AircraftState) -> bool:
        """Below the flare height: throttle off, sinking slowly to the wheels."""
        return state.alt_m <= FLARE_ALT_M

    def alt_target_m(self, state: AircraftState, lag_s: float, ground_speed_m_s: float) -> float:
        """The altitude to ask the model for: on the glide, taken ``lag_s`` ahead; in the flare,
        ``FLARE_SINK_M_S`` below the present height over one lag."""
        if self.flaring(state):
            return state.alt_m - FLARE_SINK_M_S * lag_s
        return self.glide_alt_m(self.along_m(state) + ground_speed_m_s * lag_s)


def stopped(state: AircraftState) -> bool:
    """The roll-out is over."""
    return state.airspeed_m_s <= STOPPED_M_S


class AutoMission(Protocol):
    """What the phases read of AUTO's mission runner (sitl.auto.MissionRunner)."""

    @property
    def taking_off(self) -> MissionItem | None:
        """The NAV_TAKEOFF item being flown, if any."""
        ...

    @property
    def leg(self) -> Leg | None:
        """The active leg."""
        ...

    @property
    def complete(self) -> bool:
        """The mission is over (landed, or its final leg entered)."""
        ...

    def finish_takeoff(self) -> None:
        """The take-off item is complete."""
        ...

    def finish_landing(self) -> None:
        """The wheels touched at the end of the landing leg."""
        ...


def next_phase(takeoff: Takeoff | None, landing: Landing | None, runner: AutoMission, state: AircraftState, *,
               home_alt_m: float, on_ground: bool) -> tuple[Takeoff | None, Landing | None, list[str]]:
    """AUTO's take-off and landing after this step, and what the vehicle says about them: a
    take-off begins at a NAV_TAKEOFF item and ends at its altitude; a landing begins with
    the landing leg (from the height the aircraft is at)."""
    said = []
    item = runner.taking_off
    if item is not None and takeoff is None:
        alt = item.alt_m - home_alt_m if item.frame in (0, 5) else item.alt_m
        takeoff = Takeoff(seq=item.seq, alt_m=alt, heading_rad=state.heading_rad)
        said.append(f"Takeoff to {alt:.0f} m")
    if takeoff is not None and not on_ground and takeoff.done(state):
        runner.finish_takeoff()
        takeoff = None
        said.append("Takeoff complete")
    leg = runner.leg
    if landing is None and leg is not None and leg.landing and leg.line is not None and not on_ground:
        landing = Landing(seq=leg.item_seq, line=leg.line, start_alt_m=state.alt_m)
        said.append("Landing approach")
    return takeoff, landing, said


class Airfield:
    """AUTO's own take-off and landing for one vehicle: whether it is on the wheels, the
    take-off or landing in progress, and what each step of them asks of the vehicle."""

    def __init__(self, *, on_ground: bool) -> None:
        self.on_ground = on_ground
        self.takeoff: Takeoff | None = None
        self.landing: Landing | None = None

    def update(self, runner: AutoMission, state: AircraftState, *, in_auto: bool, home_alt_m: float) -> list[str]:
        """Begin or end the take-off and the landing for this step (nothing outside AUTO); what to say."""
        if not in_auto:
            self.takeoff = self.landing = None
            return []
        self.takeoff, self.landing, said = next_phase(self.takeoff, self.landing, runner, state,
                                                      home_alt_m=home_alt_m, on_ground=self.on_ground)
        return said

    def bank_command(self, state: AircraftState, bank_limit_rad: float) -> Command | None:
        """The take-off's wings-level command on the runway heading, None when not taking off."""
        if self.takeoff is None:
            return None
        return Command(bank_rad=self.takeoff.bank_rad(state, bank_limit_rad))

    def vertical(self, state: AircraftState, wind: Wind, alt_tau_s: float) -> tuple[float, float] | None:
        """(altitude target [m], throttle) of the take-off or the landing, None otherwise."""
        if self.takeoff is not None:
            return self.takeoff.alt_m, 1.0
        if self.landing is not None:
            target = self.landing.alt_target_m(state, alt_tau_s, state.ground_speed_m_s(wind))
            return target, 0.0 if self.landing.flaring(state) else 0.35
        return None

    def approach_speed_m_s(self, airspeed_min_m_s: float, cruise_m_s: float) -> float | None:
        """The landing's airspeed (TECS_LAND_ARSPD unset: between the minimum and cruise), else None."""
        return None if self.landing is None else 0.5 * (airspeed_min_m_s + cruise_m_s)

    def touch_down(self, runner: AutoMission) -> list[str]:
        """The wheels touched: on the ground; a landing in progress is complete. What to say."""
        self.on_ground = True
        if self.landing is None:
            return []
        runner.finish_landing()
        self.landing = None
        return ["Touchdown"]

    def roll(self, state: AircraftState, *, rolling: bool, rotate_m_s: float, dt_s: float) -> tuple[AircraftState, str]:
        """One step on the wheels: the take-off roll (``rolling``) or braking. The new state and
        what happened: "airborne" (the rotate speed reached), "stopped" or ""."""
        new = roll_on_ground(state, TAKEOFF_ACCEL_M_S2 if rolling else -BRAKE_M_S2, dt_s)
        if rolling and new.airspeed_m_s >= rotate_m_s:
            self.on_ground = False
            return new, "airborne"
        return new, "stopped" if not rolling and stopped(new) else ""
