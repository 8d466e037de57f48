"""The fake vehicle's payload: servo outputs, relays, a camera and a gripper.

What the DO commands act on (sitl/payload_commands.py decodes them), so that a test can
see that they happened: servo outputs in SERVO_OUTPUT_RAW, relays in RELAY_STATUS, each
picture as a CAMERA_FEEDBACK with where it was taken. As ArduPilot:
- DO_SET_SERVO / DO_REPEAT_SERVO act on outputs 5-16 (1-4 fly the aircraft); a repeat
  toggles between the PWM and the trim (1500) ``count`` times, one switch per half cycle;
- DO_SET_RELAY (0 off, 1 on, 2 toggle) / DO_REPEAT_RELAY on relays 0-5;
- the camera takes a picture whenever the aircraft is ``trigger_distance_m`` from the
  last one (straight line, AP_Camera), on DO_DIGICAM_CONTROL's shoot, and every
  ``interval_s`` after IMAGE_START_CAPTURE (``total`` pictures, 0 = until stopped);
- the gripper is on output 9 (SERVO9_FUNCTION gripper): release 1100, grab 1900
  (GRIP_RELEASE, GRIP_GRAB).
Pure: time and position come in as arguments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from carrot_mav.core.geo import PointNE

SERVO_COUNT = 16
FIRST_FREE_SERVO = 5
RELAY_COUNT = 6
TRIM_PWM = 1500
GRIPPER_SERVO = 9
GRIP_RELEASE_PWM, GRIP_GRAB_PWM = 1100, 1900


@dataclass(frozen=True, kw_only=True, slots=True)
class Picture:
    """One picture: its number (1, 2, ...), simulated time [s], where (local metres) and the
    height above home [m]."""

    index: int
    time_s: float
    position: PointNE
    alt_m: float = 0.0


@dataclass(slots=True)
class _Repeat:
    """A repeating servo or relay: output/relay number, the two states, switches left."""

    number: int
    on: int
    off: int
    switches_left: int
    half_cycle_s: float
    next_s: float
    state_on: bool = False


@dataclass(slots=True)
class Payload:
    """Servo PWMs (index 0 = output 1), relay states, the camera's settings and pictures."""

    servos: list[int] = field(default_factory=lambda: [TRIM_PWM] * SERVO_COUNT)
    relays: list[bool] = field(default_factory=lambda: [False] * RELAY_COUNT)
    trigger_distance_m: float = 0.0
    interval_s: float = 0.0
    interval_left: int = 0  # pictures still to take at the interval; -1 = until stopped
    next_interval_s: float = 0.0
    pictures: int = 0
    roi: tuple[float, float, float] | None = None  # lat, lon, alt of the region of interest
    _last_shot: PointNE | None = None
    _shutter_pending: bool = False
    _repeats: list[tuple[str, _Repeat]] = field(default_factory=list)

    # ---- commands (True = accepted) ----------------------------------------------------
    def set_servo(self, number: int, pwm: int) -> bool:
        """DO_SET_SERVO: output ``number`` (5-16) to ``pwm`` [us] (800-2200); ends a repeat on it."""
        if not FIRST_FREE_SERVO <= number <= SERVO_COUNT or not 800 <= pwm <= 2200:
            return False
        self._repeats = [(kind, r) for kind, r in self._repeats if not (kind == "servo" and r.number == number)]
        self.servos[number - 1] = pwm
        return True

    def repeat_servo(self, number: int, pwm: int, count: int, cycle_s: float, now_s: float) -> bool:
        """DO_REPEAT_SERVO: toggle output ``number`` between ``pwm`` and the trim ``count`` times,
        one cycle every ``cycle_s`` [s], starting at ``now_s``."""
        if not self.set_servo(number, TRIM_PWM) or count < 1 or not cycle_s > 0:
            return False
        job = _Repeat(number=number, on=pwm, off=TRIM_PWM, switches_left=2 * count, half_cycle_s=cycle_s / 2,
                      next_s=now_s)
        self._repeats.append(("servo", job))
        return True

    def set_relay(self, number: int, setting: int) -> bool:
        """DO_SET_RELAY: relay ``number`` (0-5) off (0), on (1) or toggled (2); ends a repeat on it."""
        if not 0 <= number < RELAY_COUNT or setting not in (0, 1, 2):
            return False
        self._repeats = [(kind, r) for kind, r in self._repeats if not (kind == "relay" and r.number == number)]
        self.relays[number] = (not self.relays[number]) if setting == 2 else bool(setting)
        return True

    def repeat_relay(self, number: int, count: int, cycle_s: float, now_s: float) -> bool:
        """DO_REPEAT_RELAY: toggle relay ``number`` ``count`` times, one cycle every ``cycle_s`` [s]."""
        if not 0 <= number < RELAY_COUNT or count < 1 or not cycle_s > 0:
            return False
        job = _Repeat(number=number, on=1, off=0, switches_left=2 * count, half_cycle_s=cycle_s / 2, next_s=now_s,
                      state_on=self.relays[number])
        self._repeats.append(("relay", job))
        return True

    def gripper(self, grab: bool) -> None:
        """DO_GRIPPER: grab (True) or release the load (output 9)."""
        self.servos[GRIPPER_SERVO - 1] = GRIP_GRAB_PWM if grab else GRIP_RELEASE_PWM

    def set_trigger_distance(self, distance_m: float, shoot_now: bool) -> bool:
        """DO_SET_CAM_TRIGG_DIST: a picture every ``distance_m`` [m] (0 = stop), the first where it
        starts; ``shoot_now`` takes one at once even when stopping."""
        if not (math.isfinite(distance_m) and distance_m >= 0.0):
            return False
        self.trigger_distance_m = distance_m
        self._last_shot = None
        self._shutter_pending = shoot_now or distance_m > 0.0  # the first picture where it starts
        return True

    def shoot(self) -> None:
        """DO_DIGICAM_CONTROL shoot: one picture at the next step."""
        self._shutter_pending = True

    def start_capture(self, interval_s: float, total: int, now_s: float) -> bool:
        """IMAGE_START_CAPTURE: ``total`` pictures (0 = until stopped) every ``interval_s`` [s];
        interval 0 = one picture now."""
        if not (math.isfinite(interval_s) and interval_s >= 0.0 and total >= 0):
            return False
        if interval_s == 0.0:
            self._shutter_pending = True
            return True
        self.interval_s, self.interval_left, self.next_interval_s = interval_s, total or -1, now_s
        return True

    def stop_capture(self) -> None:
        """IMAGE_STOP_CAPTURE: no more pictures at the interval."""
        self.interval_left = 0

    # ---- time ---------------------------------------------------------------------------
    def step(self, now_s: float, position: PointNE, alt_m: float = 0.0) -> list[Picture]:
        """Advance the repeats and the camera to ``now_s``; the pictures taken."""
        self._run_repeats(now_s)
        shoot = self._shutter_pending
        self._shutter_pending = False
        if self.trigger_distance_m > 0.0 and self._last_shot is not None:
            moved = math.hypot(position.north_m - self._last_shot.north_m, position.east_m - self._last_shot.east_m)
            shoot = shoot or moved >= self.trigger_distance_m
        if self.interval_left != 0 and now_s >= self.next_interval_s:
            shoot = True
            self.next_interval_s += self.interval_s
            if self.interval_left > 0:
                self.interval_left -= 1
        if not shoot:
            return []
        self.pictures += 1
        self._last_shot = position
        return [Picture(index=self.pictures, time_s=now_s, position=position, alt_m=alt_m)]

    def _run_repeats(self, now_s: float) -> None:
        for kind, job in self._repeats:
            while job.switches_left > 0 and now_s >= job.next_s:
                job.state_on = not job.state_on
                job.switches_left -= 1
                job.next_s += job.half_cycle_s
                if kind == "servo":
                    self.servos[job.number - 1] = job.on if job.state_on else job.off
                else:
                    self.relays[job.number] = job.state_on
        self._repeats = [(kind, job) for kind, job in self._repeats if job.switches_left > 0]

    @property
    def relay_bits(self) -> int:
        """Relays that are on, as RELAY_STATUS's bit mask."""
        return sum(1 << i for i, on in enumerate(self.relays) if on)
