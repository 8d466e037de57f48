"""Offline closed loop: mission -> sequencer -> law -> point-mass model, no MAVLink.

Owns the scalar simulator and its start state; used by ``carrot-mav simulate``, the
comparison (carrot_mav.lab.compare), the evaluation grid (carrot_mav.lab.grid) and, as its
reference, the vectorised sweep. Simulated time only.

What the law knows (``simulation.law_inputs``): ``estimated``, the default, feeds the law and
the sequencer what a companion would have: course, ground speed, airspeed and heading measured
with noise (carrot_mav.lab.sensors) and the wind estimated from them
(carrot_mav.core.wind_estimate, the companion's estimator); ``truth`` feeds the model's exact
state and wind (the paper's figures; the vectorised sweep flies that). Either way the law plans
with the config's bank limit (the autopilot's ROLL_LIMIT_DEG, which a companion can read) and
ideal turns (efficiency 1): the airframe it flies, ``airframe`` (default: the ``model``
section), may have another roll time constant and turn efficiency, which the law is not told.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from carrot_mav.core import pilot
from carrot_mav.core.errors import MissionError
from carrot_mav.core.follower import TurnRateLoop
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.leg_plan import Plan, plan_legs
from carrot_mav.core.legs import Leg
from carrot_mav.core.metrics import distance_to_path, planned_shapes, tracking_summary
from carrot_mav.core.mission import Mission, MissionItem
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.pilot import airframe_plan_of, carrot_steer, wind_hold_of
from carrot_mav.core.strong_wind import WindRecord
from carrot_mav.core.wind_estimate import WindEstimator
from carrot_mav.files.config import Config, law_choice
from carrot_mav.lab.sensors import Measured, SensorNoise, Sensors

TRACE_FIELDS = (
    "time_s", "north_m", "east_m", "alt_m", "course_rad", "ground_speed_m_s", "yaw_rate_rad_s",
    "lateral_accel_m_s2", "xtrack_m", "along_track_m", "leg", "item_seq", "vtp_north_m",
    "vtp_east_m", "wind_hold", "wind_est_north_m_s", "wind_est_east_m_s", "path_m",
)
"""The per-step trace (position, course and ground speed are the model's truth); ``wind_hold``: 1
while the carrot law holds against a wind it cannot beat (carrot_mav.core.strong_wind), else 0;
``wind_est_*``: the wind the law was given (NaN: none)."""


def model_params(config: Config) -> ModelParams:
    """The point-mass model's parameters from the ``model`` section (bank limit from ``guidance``)."""
    m = config.model
    return ModelParams(
        bank_limit_rad=config.bank_limit_rad,
        bank_tau_s=m.bank_tau_s,
        turn_efficiency=m.turn_efficiency,
        alt_tau_s=m.alt_tau_s,
        climb_rate_max_m_s=m.climb_rate_max_m_s,
        airspeed_tau_s=m.airspeed_tau_s,
    )


@dataclass(frozen=True, kw_only=True)
class SimResult:
    """A finished simulation: the summary (DESIGN.md keys), the per-step trace, the legs."""

    summary: dict
    trace: dict[str, np.ndarray]
    legs: list[Leg]
    origin: GeoPoint
    notes: list[str] = field(default_factory=list)


def mission_origin(mission: Mission) -> GeoPoint:
    """Home (item 0) if it has a position, else the first item with one."""
    candidates: list[MissionItem] = list(mission.items[:1]) + [i for i in mission.items[1:] if i.has_position]
    for item in candidates:
        if item.lat_deg != 0.0 or item.lon_deg != 0.0:
            return GeoPoint(lat_deg=item.lat_deg, lon_deg=item.lon_deg,
                            alt_m=item.alt_m if item.seq == 0 else 0.0)
    raise MissionError(f"{mission.source}: no home and no item with a position")


def guide(nav: NavState, leg: Leg, config: Config) -> Guidance:
    """The carrot law for the leg's shape (the ``carrot`` laws only)."""
    return carrot_steer(nav, leg, config.gains)


def make_pilot(mission: Mission, origin: GeoPoint, config: Config, start: PointNE, start_alt_m: float):
    """The sequencer and the law ``(nav, leg, time_s) -> Guidance`` for ``guidance.law``."""
    return pilot.make_pilot(mission, origin, law_choice(config), start=start, start_alt_m=start_alt_m)


def start_aircraft_state(mission: Mission, legs: list[Leg], config: Config) -> AircraftState:
    """The model's state at the start of a simulated flight: the mission's start state where it
    gives one, else the origin at the first leg's altitude and the cruise airspeed, pointed at the
    first leg's end."""
    start = mission.start
    north = start.north_m if start else 0.0
    east = start.east_m if start else 0.0
    alt = start.alt_m if start and start.alt_m is not None else legs[0].alt_m
    speed = (start.airspeed_m_s if start and start.airspeed_m_s is not None
             else config.model.cruise_airspeed_m_s)
    if start and start.course_rad is not None:
        course = start.course_rad
    else:
        target = legs[0].end_point
        course = math.atan2(target.east_m - east, target.north_m - north)
    return AircraftState(north_m=north, east_m=east, alt_m=alt, heading_rad=course, airspeed_m_s=speed)


def start_plan(mission: Mission, config: Config) -> tuple[GeoPoint, PointNE, Plan]:
    """Where a simulated flight starts (the mission's start state, else home) and the dry
    run of its legs from there, at the start altitude (else the first leg's)."""
    origin = mission_origin(mission)
    settings = config.sequencer_settings
    start = mission.start
    start_point = PointNE(north_m=start.north_m if start else 0.0, east_m=start.east_m if start else 0.0)
    first_alt = start.alt_m if start and start.alt_m is not None else None
    plan = plan_legs(mission, origin, settings, start_point, first_alt or 0.0)
    if first_alt is None and plan.legs:
        plan = plan_legs(mission, origin, settings, start_point, plan.legs[0].alt_m)
    return origin, start_point, plan


def lab_mission(mission: Mission, config: Config) -> Mission:
    """``mission`` with the lab's end-of-mission rule (``simulation.end_of_mission``)."""
    return replace(mission, end_of_mission=config.simulation.end_of_mission)


class LawInputs:
    """What the law and the sequencer are given each step (``simulation.law_inputs``):
    ``read(time_s, state, wind)`` -> (the measurements, the wind estimate or None).

    ``truth``: the model's exact velocity, airspeed and heading and the exact wind;
    ``estimated``: carrot_mav.lab.sensors' measurements and the companion's wind estimator
    (carrot_mav.core.wind_estimate) on them. ``sensors``: None in truth mode.
    """

    def __init__(self, mode: str, noise: SensorNoise, seed: int) -> None:
        if mode not in ("estimated", "truth"):
            raise ValueError(f"law inputs must be estimated or truth, got {mode!r}")
        self.mode = mode
        self.sensors = Sensors(noise, seed) if mode == "estimated" else None
        self.estimator = WindEstimator()

    def read(self, time_s: float, state: AircraftState, wind: Wind) -> tuple[Measured, tuple[float, float] | None]:
        """This step's measurements and wind estimate [m/s] (north, east)."""
        if self.sensors is None:
            vn, ve = state.ground_velocity(wind)
            exact = Measured(ground_north_m_s=vn, ground_east_m_s=ve, airspeed_m_s=state.airspeed_m_s,
                             heading_rad=state.heading_rad)
            return exact, (vn - state.airspeed_m_s * math.cos(state.heading_rad),
                           ve - state.airspeed_m_s * math.sin(state.heading_rad))
        m = self.sensors.measure(state, wind)
        return m, self.estimator.update(time_s, m.ground_north_m_s, m.ground_east_m_s, m.airspeed_m_s, m.heading_rad)

    def summary(self) -> dict:
        """``law_inputs`` and, when estimated, ``sensors``: the noise model and this flight's biases."""
        if self.sensors is None:
            return {"law_inputs": self.mode, "sensors": None}
        return {"law_inputs": self.mode, "sensors": {
            **self.sensors.noise.as_dict(), "airspeed_bias_m_s": round(self.sensors.airspeed_bias_m_s, 6),
            "heading_bias_deg": round(math.degrees(self.sensors.heading_bias_rad), 6)}}


class BankOutput:
    """The companion's attitude profile in the loop: the law's turn rate becomes a bank command
    through carrot_mav.core.follower.TurnRateLoop (the ``companion`` section's gain and trim
    limit), which learns the airframe's turn efficiency from the measured heading and roll."""

    def __init__(self, config: Config) -> None:
        c = config.companion
        self.loop = TurnRateLoop(gain_per_s=c.turn_rate_gain, trim_limit=c.turn_trim_limit,
                                 bank_limit_rad=config.bank_limit_rad)

    def bank_rad(self, time_s: float, measured: Measured, roll_rad: float, rate_rad_s: float) -> float:
        """The bank to command [rad] for the law's ``rate_rad_s`` after this step's measurements."""
        self.loop.observe(time_s, measured.heading_rad, roll_rad=roll_rad, airspeed_m_s=measured.airspeed_m_s)
        return self.loop.bank_for(rate_rad_s, measured.airspeed_m_s)


def simulate(mission: Mission, config: Config, wind: Wind | None = None, *, airframe: ModelParams | None = None,
             noise: SensorNoise | None = None, turn_loop: bool = False) -> SimResult:
    """Fly ``mission`` from its start (home by default) until it is complete and has
    settled on its final leg, its fixed duration has passed, or the time limit; the end
    of the mission is the config's ``simulation.end_of_mission``. ``airframe``: the true
    airframe (default: ``model_params(config)``); ``noise``: the sensors' noise model
    (default ``SensorNoise()``) when ``simulation.law_inputs`` is ``estimated``;
    ``turn_loop``: command bank through the companion's turn-rate loop (``BankOutput``)
    instead of handing the model the turn rate."""
    wind = wind or Wind()
    mission = lab_mission(mission, config)
    origin, start_point, plan = start_plan(mission, config)
    legs = list(plan.legs)
    state = start_aircraft_state(mission, legs, config)
    sequencer, law = make_pilot(mission, origin, config, start_point, state.alt_m)
    hold, record = wind_hold_of(law), WindRecord()
    inputs = LawInputs(config.simulation.law_inputs, noise or SensorNoise(), config.simulation.sensor_seed)
    params = airframe or model_params(config)
    banker = BankOutput(config) if turn_loop else None
    dt = config.simulation.dt_s
    limit_s = mission.duration_s or config.simulation.max_time_s
    settle_s = config.simulation.settle_time_s
    cruise = config.model.cruise_airspeed_m_s
    rows: list[tuple] = []
    t = 0.0
    complete_at: float | None = None
    steps = math.ceil(limit_s / dt - 1e-9)
    for k in range(steps + 1):
        t = k * dt
        position = PointNE(north_m=state.north_m, east_m=state.east_m)
        measured, wind_estimate = inputs.read(t, state, wind)
        ground_speed, course = measured.ground_speed_m_s, measured.course_rad
        record.observe(t, wind_estimate, measured.airspeed_m_s)
        leg = sequencer.update(position, state.alt_m, t, ground_speed, wind_m_s=wind_estimate, course_rad=course)
        if sequencer.finished and complete_at is None:
            complete_at = t
        nav = NavState(position=position, course_rad=course, ground_speed_m_s=ground_speed,
                       heading_rad=measured.heading_rad, airspeed_m_s=measured.airspeed_m_s, wind_m_s=wind_estimate,
                       roll_rad=state.bank_rad)
        g = law(nav, leg, t)
        west = wind_estimate or (math.nan, math.nan)
        rows.append((t, state.north_m, state.east_m, state.alt_m, state.course_rad(wind), state.ground_speed_m_s(wind),
                     g.yaw_rate_rad_s, g.lateral_accel_m_s2, g.xtrack_m, g.along_track_m, leg.index,
                     leg.item_seq, g.vtp.north_m, g.vtp.east_m, float(hold is not None and hold.holding),
                     west[0], west[1]))
        if k == steps:
            break
        if mission.duration_s is None and complete_at is not None and t - complete_at >= settle_s:
            break
        bank = None if banker is None else banker.bank_rad(t, measured, state.bank_rad, g.yaw_rate_rad_s)
        command = Command(turn_rate_rad_s=g.yaw_rate_rad_s, bank_rad=bank, alt_m=leg.alt_m,
                          airspeed_m_s=leg.speed_m_s or cruise)
        state = step(state, command, params, wind, dt)
    columns = list(zip(*rows))
    trace = {name: np.asarray(col, dtype=float) for name, col in zip(TRACE_FIELDS, columns)}
    shapes = planned_shapes(legs)
    trace["path_m"] = distance_to_path(trace["north_m"], trace["east_m"], shapes)
    metrics = tracking_summary(trace["xtrack_m"], trace["path_m"])
    summary = {
        "completed": sequencer.complete,
        "legs_total": len(legs),
        "legs_completed": sequencer.legs_completed,
        "flight_time_s": round(float(trace["time_s"][-1]), 6),
        **{k: v for k, v in metrics.items() if k != "capture_step"},
        "capture_time_s": (None if metrics["capture_step"] is None
                           else float(trace["time_s"][metrics["capture_step"]])),
        "waypoints_reached": list(sequencer.reached),
        "waypoints_missed": list(sequencer.missed),
        "jump_capped": sequencer.capped,
        "effort": float(np.sum(trace["lateral_accel_m_s2"] ** 2) * dt),
        "wind": {"north_m_s": wind.north_m_s, "east_m_s": wind.east_m_s},
        **record.summary(hold),
        "wind_estimate_error_rms_m_s": _wind_error_rms(trace, wind),
        **inputs.summary(),
        "turn_trim": None if banker is None else round(banker.loop.trim, 6),
        "law": config.guidance.law,
        "notes": list(sequencer.notes),
    }
    if (plan := airframe_plan_of(law)) is not None:
        summary["airframe"] = plan.estimator.summary()
    return SimResult(summary=summary, trace=trace, legs=legs, origin=origin, notes=list(sequencer.notes))


def _wind_error_rms(trace: dict[str, np.ndarray], wind: Wind) -> float | None:
    """RMS over the flight of |wind estimate - true wind| [m/s] (None: no estimate)."""
    dn = trace["wind_est_north_m_s"] - wind.north_m_s
    de = trace["wind_est_east_m_s"] - wind.east_m_s
    ok = np.isfinite(dn) & np.isfinite(de)
    if not np.any(ok):
        return None
    return round(float(np.sqrt(np.mean(dn[ok] ** 2 + de[ok] ** 2))), 6)


def write_log(result: SimResult, path) -> None:
    """Write a simulation as a flight log (the same CSV as ``fly``; mode SIM, profile sim)."""
    from carrot_mav.core.geo import ne_to_geodetic
    from carrot_mav.files.flightlog import FlightLogWriter, leg_columns

    trace = result.trace
    lat, lon = ne_to_geodetic(trace["north_m"], trace["east_m"], result.origin)
    by_index = {leg.index: leg for leg in result.legs}
    with FlightLogWriter(path) as log:
        for k in range(len(trace["time_s"])):
            leg = by_index.get(int(trace["leg"][k]))
            row = {
                "time_s": trace["time_s"][k], "lat_deg": lat[k], "lon_deg": lon[k], "alt_m": trace["alt_m"][k],
                "north_m": trace["north_m"][k], "east_m": trace["east_m"][k],
                "course_deg": math.degrees(trace["course_rad"][k]) % 360.0,
                "ground_speed_m_s": trace["ground_speed_m_s"][k], "yaw_rate_cmd_rad_s": trace["yaw_rate_rad_s"][k],
                "lateral_accel_m_s2": trace["lateral_accel_m_s2"][k], "xtrack_m": trace["xtrack_m"][k],
                "along_track_m": trace["along_track_m"][k], "leg": int(trace["leg"][k]),
                "item_seq": int(trace["item_seq"][k]), "vtp_north_m": trace["vtp_north_m"][k],
                "vtp_east_m": trace["vtp_east_m"][k], "mode": "SIM", "profile": "sim",
            }
            if leg is not None:
                row.update(leg_columns(leg))
            log.write(row)
