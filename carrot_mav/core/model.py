"""Point-mass fixed-wing model: the fake vehicle's physics and the offline simulator's.

Owns the airframe (``ModelParams``), ``Wind``, ``AircraftState``, ``Command``, ``step`` and
the coordinated-turn relations (bank <-> turn rate, bank for a lateral acceleration).
Pure: no clock, no I/O. ``step(state, command, params, wind, dt_s)`` advances one step.

Kinematics (flat local north/east plane, heading psi from north, clockwise positive):

    ground velocity = V_air (cos psi, sin psi) + wind
    psi' = eta * g tan(phi) / V_air        (eta = turn efficiency, 1 = ideal coordinated turn)
    phi' = (phi_cmd - phi) / tau_bank      (tau_bank = 0: phi = phi_cmd at once, the paper's model)
    |phi_cmd| <= bank limit

A commanded turn rate r is turned into the bank that gives it in an ideal coordinated
turn, phi_cmd = atan(V_air r / g); a commanded bank is used as given. Altitude and
airspeed follow their targets as first-order lags, altitude also within a climb-rate limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2


@dataclass(frozen=True, kw_only=True, slots=True)
class ModelParams:
    """Airframe parameters.

    bank_limit_rad: maximum bank [rad], (0, 1.4]
    bank_tau_s: bank response time constant [s], >= 0 (0 = instant)
    turn_efficiency: achieved / ideal coordinated turn rate [-], (0, 1]
    alt_tau_s: altitude response time constant [s], > 0
    climb_rate_max_m_s: climb and sink rate limit [m/s], > 0
    airspeed_tau_s: airspeed response time constant [s], > 0
    """

    bank_limit_rad: float = math.radians(45.0)
    bank_tau_s: float = 0.5
    turn_efficiency: float = 1.0
    alt_tau_s: float = 3.0
    climb_rate_max_m_s: float = 5.0
    airspeed_tau_s: float = 2.0

    def __post_init__(self) -> None:
        if not 0.0 < self.bank_limit_rad <= 1.4:
            raise ValueError(f"bank_limit_rad must be in (0, 1.4], got {self.bank_limit_rad}")
        if self.bank_tau_s < 0.0:
            raise ValueError(f"bank_tau_s must be >= 0, got {self.bank_tau_s}")
        if not 0.0 < self.turn_efficiency <= 1.0:
            raise ValueError(f"turn_efficiency must be in (0, 1], got {self.turn_efficiency}")
        for name in ("alt_tau_s", "climb_rate_max_m_s", "airspeed_tau_s"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True, kw_only=True, slots=True)
class Wind:
    """Constant wind: the velocity the air moves with [m/s], north and east components."""

    north_m_s: float = 0.0
    east_m_s: float = 0.0

    @classmethod
    def from_meteo(cls, speed_m_s: float, from_rad: float) -> Wind:
        """Wind of ``speed_m_s`` blowing *from* bearing ``from_rad`` (meteorological)."""
        return cls(north_m_s=-speed_m_s * math.cos(from_rad), east_m_s=-speed_m_s * math.sin(from_rad))

    @property
    def speed_m_s(self) -> float:
        """Wind speed [m/s]."""
        return math.hypot(self.north_m_s, self.east_m_s)


CALM = Wind()


@dataclass(frozen=True, kw_only=True, slots=True)
class AircraftState:
    """Aircraft state in the local plane.

    north_m, east_m: position [m]; alt_m: altitude [m] (in the mission's altitude frame);
    heading_rad: direction of the nose, from north, clockwise positive [rad];
    airspeed_m_s: true airspeed [m/s]; bank_rad: bank, positive = right wing down [rad];
    turn_rate_rad_s: heading rate over the last step [rad/s]; climb_rate_m_s [m/s].
    """

    north_m: float
    east_m: float
    alt_m: float
    heading_rad: float
    airspeed_m_s: float
    bank_rad: float = 0.0
    turn_rate_rad_s: float = 0.0
    climb_rate_m_s: float = 0.0

    def ground_velocity(self, wind: Wind = CALM) -> tuple[float, float]:
        """Ground velocity (north, east) [m/s]."""
        return (
            self.airspeed_m_s * math.cos(self.heading_rad) + wind.north_m_s,
            self.airspeed_m_s * math.sin(self.heading_rad) + wind.east_m_s,
        )

    def course_rad(self, wind: Wind = CALM) -> float:
        """Course over ground [rad] (the heading when the ground speed is zero)."""
        vn, ve = self.ground_velocity(wind)
        if math.hypot(vn, ve) < 1e-9:
            return self.heading_rad
        return math.atan2(ve, vn)

    def ground_speed_m_s(self, wind: Wind = CALM) -> float:
        """Ground speed [m/s] in ``wind``."""
        return math.hypot(*self.ground_velocity(wind))


@dataclass(frozen=True, kw_only=True, slots=True)
class Command:
    """What the autopilot is asked to hold for the next step.

    Exactly one of ``turn_rate_rad_s`` (heading rate, positive right) and ``bank_rad``
    is used: ``bank_rad`` wins when both are set; neither = wings level.
    ``alt_m`` and ``airspeed_m_s`` None = keep the present target.
    """

    turn_rate_rad_s: float | None = None
    bank_rad: float | None = None
    alt_m: float | None = None
    airspeed_m_s: float | None = None


def bank_for_turn_rate(turn_rate_rad_s: float, airspeed_m_s: float) -> float:
    """Bank of an ideal coordinated turn at this rate [rad]: atan(V r / g)."""
    return math.atan(max(airspeed_m_s, 0.0) * turn_rate_rad_s / GRAVITY_M_S2)


def bank_for_accel(accel_m_s2: float, bank_limit_rad: float) -> float:
    """Bank of a coordinated turn with this lateral acceleration [rad]: atan(u / g), within
    +-``bank_limit_rad``."""
    bank = math.atan(accel_m_s2 / GRAVITY_M_S2)
    return min(max(bank, -bank_limit_rad), bank_limit_rad)


def turn_rate_for_bank(bank_rad: float, airspeed_m_s: float, efficiency: float = 1.0) -> float:
    """Heading rate at a bank [rad/s]: efficiency * g tan(phi) / V (0 at V = 0)."""
    if airspeed_m_s < 1e-3:
        return 0.0
    return efficiency * GRAVITY_M_S2 * math.tan(bank_rad) / airspeed_m_s


def _lag(value: float, target: float, tau_s: float, dt_s: float) -> float:
    if tau_s <= 0.0:
        return target
    return target + (value - target) * math.exp(-dt_s / tau_s)


def step(
    state: AircraftState,
    command: Command,
    params: ModelParams,
    wind: Wind,
    dt_s: float,
    *,
    alt_target_m: float | None = None,
    airspeed_target_m_s: float | None = None,
) -> AircraftState:
    """Advance the state by ``dt_s`` seconds under ``command`` and ``wind``.

    ``alt_target_m`` / ``airspeed_target_m_s`` are the held targets used when the
    command leaves them unset (default: the present values).
    """
    if dt_s <= 0.0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    v = state.airspeed_m_s
    bank = _lag(state.bank_rad, _bank_command(command, v, params.bank_limit_rad), params.bank_tau_s, dt_s)
    rate = turn_rate_for_bank(bank, v, params.turn_efficiency)
    heading_mid = state.heading_rad + 0.5 * rate * dt_s
    heading = wrap_pi(state.heading_rad + rate * dt_s)

    north = state.north_m + (v * math.cos(heading_mid) + wind.north_m_s) * dt_s
    east = state.east_m + (v * math.sin(heading_mid) + wind.east_m_s) * dt_s
    alt = _climb(state.alt_m, _target(command.alt_m, alt_target_m, state.alt_m), params, dt_s)
    airspeed = _lag(v, _target(command.airspeed_m_s, airspeed_target_m_s, v), params.airspeed_tau_s, dt_s)

    return replace(
        state,
        north_m=north,
        east_m=east,
        alt_m=alt,
        heading_rad=heading,
        airspeed_m_s=airspeed,
        bank_rad=bank,
        turn_rate_rad_s=rate,
        climb_rate_m_s=(alt - state.alt_m) / dt_s,
    )


def _bank_command(command: Command, airspeed_m_s: float, limit_rad: float) -> float:
    """The bank ``command`` asks for [rad]: its bank, else the bank for its turn rate at this
    airspeed, else wings level; within +-``limit_rad``."""
    if command.bank_rad is not None:
        bank_cmd = command.bank_rad
    elif command.turn_rate_rad_s is not None:
        bank_cmd = bank_for_turn_rate(command.turn_rate_rad_s, airspeed_m_s)
    else:
        bank_cmd = 0.0
    return min(max(bank_cmd, -limit_rad), limit_rad)


def _target(commanded: float | None, held: float | None, present: float) -> float:
    """The value to follow: the command's, else the held target, else the present value."""
    if commanded is not None:
        return commanded
    return held if held is not None else present


def _climb(alt_m: float, target_m: float, params: ModelParams, dt_s: float) -> float:
    """The altitude after ``dt_s`` [m]: a first-order lag toward ``target_m`` within the
    climb-rate limit."""
    alt_lagged = _lag(alt_m, target_m, params.alt_tau_s, dt_s)
    max_change = params.climb_rate_max_m_s * dt_s
    return alt_m + min(max(alt_lagged - alt_m, -max_change), max_change)
