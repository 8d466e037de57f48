"""The ``px4`` personality's vehicle: PX4's modes and OFFBOARD on the simulated aircraft.

PX4 reports and takes its mode as a main mode and a sub-mode (carrot_mav.core.modes:
``custom_mode`` bits 16-23 and 24-31; MAV_CMD_DO_SET_MODE param1 1, param2 main, param3
sub). Each PX4 mode is flown by one of the vehicle's own behaviours:

    MANUAL            wings level (MANUAL)          POSCTL        wings level, altitude held (FBWA)
    AUTO.MISSION      the stored mission (AUTO)     AUTO.LOITER   loiter where it is (LOITER)
    AUTO.RTL          home, then loiter (RTL)       AUTO.TAKEOFF  airborne already: loiter (LOITER)
    OFFBOARD          the setpoint stream (GUIDED, flown as sitl/px4_offboard.py says)

AUTO.MISSION flies the mission's own take-off and landing as the other personalities' AUTO
does (sitl/ground.py: on the ground it waits for arming, rolls out and climbs on the runway
heading to the NAV_TAKEOFF's altitude; the NAV_LAND leg is its approach, flare, touchdown
and disarm); after the last item, airborne, it says "Mission finished, loitering" and
changes to AUTO.LOITER where it is, at the last point (PX4's navigator and commander do).
AUTO.TAKEOFF in the air is complete at once: the heartbeat shows AUTO.LOITER. Mode
requests are answered as PX4's commander does: ACCEPTED, or TEMPORARILY_REJECTED when the
mode cannot run now (OFFBOARD without a live setpoint stream, AUTO.MISSION without a
feasible mission), with a STATUSTEXT; OFFBOARD asked for while only z / yaw-rate setpoints
arrive is ACKed ACCEPTED and the mode stays (measured). Main modes this vehicle does not
fly (ALTCTL, STABILIZED, ACRO, ...) are DENIED. In OFFBOARD, losing the stream for
COM_OF_LOSS_T + 0.6 s switches to AUTO.RTL. Pure: no clock, no I/O.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.model import Command
from carrot_mav.core.modes import ArduPlaneMode as Mode
from carrot_mav.core.modes import Px4AutoSubMode as Sub
from carrot_mav.core.modes import Px4MainMode as Main
from carrot_mav.core.modes import px4_custom_mode, px4_modes
from sitl.px4_offboard import OffboardSetpoint, OffboardStream, bearing_bank
from sitl.vehicle import Vehicle
from sitl.vehicle_values import SEVERITY_WARNING, NavOutput

MANUAL, CIRCLE, FBWA, AUTO, RTL, LOITER, GUIDED = (Mode.MANUAL, Mode.CIRCLE, Mode.FBWA, Mode.AUTO, Mode.RTL,
                                                   Mode.LOITER, Mode.GUIDED)

M = mavlink2
SEVERITY_CRITICAL = 2
_FLOWN_BY: dict[tuple[int, int], Mode] = {
    (Main.MANUAL, 0): MANUAL, (Main.POSCTL, 0): FBWA, (Main.AUTO, Sub.MISSION): AUTO,
    (Main.AUTO, Sub.LOITER): LOITER, (Main.AUTO, Sub.RTL): RTL, (Main.AUTO, Sub.TAKEOFF): LOITER,
    (Main.OFFBOARD, 0): GUIDED,
}
"""(main, sub) PX4 mode -> the vehicle's behaviour that flies it."""
_REPORTED = {MANUAL: (Main.MANUAL, 0), FBWA: (Main.POSCTL, 0), AUTO: (Main.AUTO, Sub.MISSION),
             LOITER: (Main.AUTO, Sub.LOITER), CIRCLE: (Main.AUTO, Sub.LOITER), RTL: (Main.AUTO, Sub.RTL),
             GUIDED: (Main.OFFBOARD, 0)}
"""The vehicle's behaviour -> the (main, sub) PX4 mode its heartbeat reports."""


class Px4Vehicle(Vehicle):
    """The simulated aircraft with PX4's modes and OFFBOARD (see the module doc)."""

    mission_seq_offset = 1
    announces_modes = False  # PX4 sends no "Mode ..." STATUSTEXT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.offboard = OffboardStream()
        self.mission_feasible = True
        self.mode_changes = 0

    @property
    def custom_mode(self) -> int:
        """HEARTBEAT.custom_mode in PX4's encoding."""
        main, sub = _REPORTED.get(self.mode, (Main.AUTO, Sub.LOITER))
        return px4_custom_mode(main, sub)

    # ---- modes ------------------------------------------------------------------------
    def request_mode(self, main: float, sub: float) -> int:
        """MAV_CMD_DO_SET_MODE (param2 main, param3 sub): the MAV_RESULT to ACK."""
        key = (int(main), int(sub) if int(main) == Main.AUTO else 0)
        target = _FLOWN_BY.get(key)
        if target is None:
            return M.MAV_RESULT_DENIED
        if target == self.mode:
            return M.MAV_RESULT_ACCEPTED
        if target == GUIDED:
            return self._request_offboard()
        if target == AUTO and not (self.runner.has_mission and self.mission_feasible):
            self._say(SEVERITY_CRITICAL, "Switching to Mission is currently not possible")
            return M.MAV_RESULT_TEMPORARILY_REJECTED
        return M.MAV_RESULT_ACCEPTED if self.set_mode(target) else M.MAV_RESULT_TEMPORARILY_REJECTED

    def request_custom_mode(self, custom_mode: int) -> int:
        """SET_MODE with a PX4 custom_mode: as ``request_mode``."""
        main, sub = px4_modes(custom_mode)
        return self.request_mode(main, sub)

    def _request_offboard(self) -> int:
        now = self.time_s
        if self.offboard.live(now):
            self.set_mode(GUIDED)
            assert self.offboard.latest is not None
            self._apply(self.offboard.latest)
            return M.MAV_RESULT_ACCEPTED
        if self.offboard.partial_live(now):
            return M.MAV_RESULT_ACCEPTED  # measured: ACKed, and the mode stays where it was
        self._say(SEVERITY_CRITICAL, "Switching to Offboard is currently not possible")
        return M.MAV_RESULT_TEMPORARILY_REJECTED

    def set_mode(self, mode: int) -> bool:
        """The vehicle's own mode change (its behaviour numbers), counted for tests. A finished
        mission's AUTO.LOITER stays on the last point (PX4's loiter keeps the orbit it is on)."""
        before = self.mode
        leg = self.runner.leg if before == AUTO and self.runner.complete else None
        ok = super().set_mode(mode)
        if ok and self.mode != before:
            self.mode_changes += 1
        if ok and mode == LOITER and leg is not None:
            self.centre = leg.end_point
        return ok

    # ---- offboard setpoints -----------------------------------------------------------
    def offboard_setpoint(self, setpoint: OffboardSetpoint) -> None:
        """One decoded setpoint arrived (flown only in OFFBOARD)."""
        self.offboard.feed(setpoint)
        if self.mode == GUIDED and setpoint.kind != "partial":
            self._apply(setpoint)

    def _apply(self, setpoint: OffboardSetpoint) -> None:
        if setpoint.kind == "attitude":
            self.set_attitude(setpoint.roll_rad, setpoint.pitch_rad, setpoint.thrust)
            return
        self.attitude_setpoint = None
        if setpoint.alt_m is not None:
            self.set_alt_target(setpoint.alt_m)

    # ---- physics ----------------------------------------------------------------------
    def step(self) -> None:
        """One physics step; in OFFBOARD, the stream-loss failsafe first."""
        if self.mode == GUIDED and self.offboard.lost(self.time_s, self.tuning.offboard_loss_timeout_s):
            self.set_mode(RTL)
            self._say(SEVERITY_WARNING, "Failsafe: offboard signal lost, returning")
        super().step()

    def _lateral_command(self) -> Command:
        latest = self.offboard.latest
        if self.mode != GUIDED or latest is None or latest.kind == "attitude":
            return super()._lateral_command()
        state, tuning = self.state, self.tuning
        course = state.course_rad(tuning.wind)
        if latest.kind == "velocity":
            self.nav = NavOutput(bank_rad=0.0, desired_course_rad=course, target_bearing_rad=course)
            return Command(bank_rad=0.0)
        assert latest.point is not None
        bank, bearing, dist = bearing_bank(state, tuning.wind, latest.point, tuning.bank_limit_rad,
                                           tuning.turn_efficiency)
        self.nav = NavOutput(bank_rad=bank, desired_course_rad=bearing, target_bearing_rad=bearing,
                             target_dist_m=dist)
        return Command(bank_rad=bank)
