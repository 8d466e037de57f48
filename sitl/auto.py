"""AUTO mode: the fake vehicle flies its stored mission with the project's core
(carrot_mav.core.pilot: the sequencer for the legs and a law to steer them). The arduplane
personality flies it as ArduPlane does, with L1 and ArduPlane's waypoint switching;
the generic vehicle with the carrot chaser.

The vehicle's AUTO is the autopilot's own, tuned independently of the companion's
config (gains below). A NAV_TAKEOFF where AUTO starts is flown by the vehicle itself
(``taking_off``, sitl/ground.py) before the sequencer begins at the next item; a NAV_LAND
is the sequencer's endless landing leg, which the vehicle flies as its approach until
the wheels touch (``finish_landing``). After the last item it orbits the last point, as
the sequencer says (the vehicle's personality may then change to RTL or, PX4, to its
loiter there), and the vehicle reports it once ("Mission complete"; PX4 "Mission finished,
..."). Pure: time comes in as an argument.

With ``stored_forms`` (the arduplane personality) AUTO flies the mission as ArduPlane stores
it, not as it was uploaded: each item as a download reads it back
(``kept_params.ardupilot_read_back``: a waypoint's hold time dropped, whole seconds and
metres, a LOITER_TIME's radius only a direction), and a loiter at its default radius (a
LOITER_TIME always; a stored radius of 1 m or less) at the WP_LOITER_RAD in force when the
sequencer starts, in the item's direction when counter-clockwise, else in WP_LOITER_RAD's
(``kept_params.as_flown``, as Plane::update_loiter).
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.guidance import CarrotGains, Guidance, NavState
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.legs import Leg
from carrot_mav.core.mission import Cmd, Mission, MissionItem
from carrot_mav.core.model import AircraftState
from carrot_mav.core.pilot import LawChoice, Steer, make_pilot
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.mavlink.kept_params import ardupilot_read_back, as_flown
from sitl.params import Tuning


class MissionRunner:
    """The stored mission, the current item and, while in AUTO, the sequencer."""

    def __init__(self, home: GeoPoint, *, law: str = "carrot", stored_forms: bool = False) -> None:
        self.home = home
        self.law = law
        self.stored_forms = stored_forms  # fly the items as ArduPlane stores them (module docstring)
        self._steer: Steer | None = None  # made with the sequencer
        self._start_seq: int  # the item AUTO starts from (set when it starts flying)
        self.mission: Mission | None = None
        self.current_seq = 1
        self.sequencer: Sequencer | None = None
        self.speed_m_s: float | None = None
        self._reached_reported = 0
        self._complete_reported = False
        self._flying = False
        self.started = False  # flown since the mission was loaded (PAUSED once AUTO is left)
        self._reached_extra: list[int] = []  # items done outside the sequencer (take-off, landing)
        self._landed = False

    @property
    def has_mission(self) -> bool:
        """A mission with at least one item after home (AUTO can fly it)."""
        return self.mission is not None and len(self.mission.items) > 1

    @property
    def count(self) -> int:
        """Number of stored items, home included."""
        return 0 if self.mission is None else len(self.mission.items)

    @property
    def active(self) -> bool:
        """Flying the mission (in AUTO)."""
        return self._flying

    @property
    def complete(self) -> bool:
        """The mission is over, as an autopilot's AUTO ends it: landed, or the sequencer has run out
        of items (the final, endless leg entered, not a landing approach), whether or not every
        waypoint was passed closely (that is the companion's measure, ``Sequencer.complete``).
        Stays true when AUTO is left afterwards, until the mission is started or loaded again."""
        if self._landed or self._complete_reported:
            return True
        return self.sequencer is not None and self.sequencer.finished and not self.sequencer.leg.landing

    @property
    def taking_off(self) -> MissionItem | None:
        """The NAV_TAKEOFF item AUTO is flying now (before the sequencer starts), or None."""
        if not self._flying or self.sequencer is not None or self.mission is None:
            return None
        item = self.mission.items[self._start_seq]
        return item if item.command == Cmd.NAV_TAKEOFF else None

    def finish_takeoff(self) -> None:
        """The take-off item is complete: the mission goes on from the item after it."""
        assert self.mission is not None
        self._reached_extra.append(self._start_seq)
        self._start_seq = min(self._start_seq + 1, len(self.mission.items) - 1)
        self.current_seq = self._start_seq

    def finish_landing(self) -> None:
        """The wheels touched at the end of the landing leg: its item is reached, the mission is over."""
        leg = self.leg
        if leg is not None and leg.landing:
            self._reached_extra.append(leg.item_seq)
        self._landed = True

    def local(self, lat_deg: float, lon_deg: float) -> PointNE:
        """A geodetic point as local north / east of home [m]."""
        north, east = geodetic_to_ne(lat_deg, lon_deg, self.home)
        return PointNE(north_m=float(north), east_m=float(east))

    def load(self, items: tuple[MissionItem, ...]) -> None:
        """A new stored mission (item 0 = home). Restarts the sequencer if flying it."""
        self.mission = Mission(items=tuple(items), source="<vehicle>") if items else None
        self.started = self.active
        self._complete_reported = False
        self._landed = False
        if self.current_seq >= self.count or self.current_seq < 1:
            self.current_seq = 1
        if self.active:
            if self.has_mission:
                self.start()
            else:
                self.stop()

    def set_current(self, seq: int) -> None:
        """Make ``seq`` the current item; if flying, fly on toward it from here."""
        self.current_seq = seq
        if self.active:
            self.start()

    def start(self) -> None:
        """Fly toward the current item from wherever the aircraft is at the next update."""
        assert self.mission is not None
        self._flying = True
        self.started = True
        self.sequencer = None
        self.speed_m_s = None
        self._reached_reported = 0
        self._complete_reported = False
        self._landed = False
        self._reached_extra = []
        self._mission_from_current()

    def _mission_from_current(self) -> None:
        assert self.mission is not None
        self._flown = self.mission
        self._start_seq = max(1, min(self.current_seq, len(self.mission.items) - 1))

    def stop(self) -> None:
        """Stop flying the mission (AUTO left); the current item is kept."""
        self._flying = False
        self.sequencer = None
        self.speed_m_s = None

    def update(self, state: AircraftState, tuning: Tuning, time_s: float) -> Guidance:
        """Advance the sequencer to this position and steer along the active leg."""
        wind = tuning.wind
        position = PointNE(north_m=state.north_m, east_m=state.east_m)
        if self.sequencer is None or self._steer is None:  # both made, and reset, together
            settings = SequencerSettings(
                acceptance_radius_m=tuning.acceptance_radius_m, loiter_radius_m=tuning.loiter_radius_m,
                bank_limit_rad=min(tuning.bank_limit_rad, 1.4), cruise_speed_m_s=tuning.cruise_airspeed_m_s,
                turn_anticipation=False, max_jump_repeats=None, alt_tolerance_m=5.0, orbit_entry_anticipation=False,
                loiter_exit_alignment=False, anticipation_max_turn_rad=math.radians(170.0), anticipation_wind=False,
                anticipation_lead_s=0.0, hand_over_landing=False)
            bank = min(tuning.bank_limit_rad, 1.4)
            choice = LawChoice(law=self.law, gains=_gains(tuning), settings=settings,
                               l1=L1Params(period_s=tuning.l1_period_s, damping=tuning.l1_damping, xtrack_i_gain=0.02,
                                           wp_radius_m=tuning.acceptance_radius_m, bank_limit_rad=bank))
            flown = stored_mission(self._flown, tuning) if self.stored_forms else self._flown
            self.sequencer, self._steer = make_pilot(flown, self.home, choice, start=position,
                                                     start_seq=self._start_seq,
                                                     start_alt_m=state.alt_m)
        leg = self.sequencer.update(position, state.alt_m, time_s, state.ground_speed_m_s(wind))
        self.current_seq = leg.item_seq
        self.speed_m_s = leg.speed_m_s
        nav = NavState(position=position, course_rad=state.course_rad(wind),
                       ground_speed_m_s=state.ground_speed_m_s(wind), heading_rad=state.heading_rad,
                       airspeed_m_s=state.airspeed_m_s)
        return self._steer(nav, leg, time_s)

    @property
    def leg(self) -> Leg | None:
        """The leg being flown, None when not flying."""
        return None if self.sequencer is None else self.sequencer.leg

    def alt_m(self, default_m: float) -> float:
        """Altitude target of the active leg [m above home], ``default_m`` without one."""
        leg = self.leg
        return default_m if leg is None else leg.alt_m

    def target_bearing(self, position: PointNE) -> float:
        """Bearing from ``position`` to the active leg's end [rad], 0 without a leg."""
        leg = self.leg
        if leg is None:
            return 0.0
        end = leg.end_point
        return math.atan2(end.east_m - position.east_m, end.north_m - position.north_m)

    def target_dist(self, position: PointNE) -> float:
        """Distance from ``position`` to the active leg's end [m], 0 without a leg."""
        leg = self.leg
        if leg is None:
            return 0.0
        end = leg.end_point
        return math.hypot(end.east_m - position.east_m, end.north_m - position.north_m)

    def take_reached(self) -> list[int]:
        """Seqs of the items reached since the last call (the take-off and the landing too)."""
        extra, self._reached_extra = self._reached_extra, []
        if self.sequencer is None:
            return extra
        new = self.sequencer.reached[self._reached_reported:]
        self._reached_reported = len(self.sequencer.reached)
        return [*new, *extra]

    def take_actions(self) -> list:
        """The DO commands of the legs entered since the last call (the vehicle runs them)."""
        return [] if self.sequencer is None else self.sequencer.take_actions()

    def just_completed(self) -> bool:
        """True once, at the first call after the mission completed."""
        if not self._complete_reported and self.complete:
            self._complete_reported = True
            return True
        return False


def stored_mission(mission: Mission, tuning: Tuning) -> Mission:
    """``mission`` as ArduPlane stores and flies it, with the tuning's WP_LOITER_RAD (module docstring)."""
    radius = tuning.loiter_radius_m if tuning.loiter_clockwise else -tuning.loiter_radius_m
    return replace(mission, items=tuple(as_flown(ardupilot_read_back(item), radius) for item in mission.items))


def _gains(tuning: Tuning) -> CarrotGains:
    return CarrotGains(lookahead_m=20.0, lookahead_time_s=2.5, k1=0.8, k2=0.0,
                       orbit_lookahead_rad=math.radians(30.0), bank_limit_rad=min(tuning.bank_limit_rad, 1.4),
                       intercept_limit_rad=math.radians(45.0), curvature_feedforward=True,
                       min_ground_speed_m_s=3.0, orbit_tangent=False, wind_rate_correction=False, reversal_upwind=False,
                       slow_wind_heading=False)
