"""Offline closed loop: mission -> sequencer -> law -> point-mass model, no MAVLink.

Owns the scalar simulator and its start state; used by ``carrot-mav simulate``, the
comparison (carrot_mav.lab.compare), the evaluation grid (carrot_mav.lab.grid) and, as its
reference, the vectorised sweep. Simulated time only.

What the law knows (``simulation.law_inputs``): ``estimated``, the default, feeds the law and
the sequencer what a companion would have: course, ground speed, airspeed and heading measured
with noise (carrot_mav.lab.sensors) and the wind estimated from them
(carrot_mav.core.wind_estimate, the companion's estimator); ``truth`` feeds the model's exact
state and wind (the paper's figures); the vectorised sweep flies either, as told. Either way the law plans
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
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.leg_plan import Plan, plan_legs
from carrot_mav.core.legs import Leg
from carrot_mav.core.metrics import distance_to_path, planned_shapes, tracking_summary
from carrot_mav.core.mission import Mission, MissionItem
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.pilot import airframe_plan_of, carrot_steer, wind_hold_of
from carrot_mav.core.strong_wind import WindRecord
from carrot_mav.files.config import Config, law_choice
from carrot_mav.lab.sensors import Measured, SensorNoise
from carrot_mav.lab.sim_companion import BankOutput, LawInputs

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


def simulate(mission: Mission, config: Config, wind: Wind | None = None, *, airframe: ModelParams | None = None,
             noise: SensorNoise | None = None, turn_loop: bool = False) -> SimResult:
    """Fly ``mission`` from its start (home by default) until it is complete and has
    settled on its final leg, its fixed duration has passed, or the time limit; the end
    of the mission is the config's ``simulation.end_of_mission``. ``airframe``: the true
    airframe (default: ``model_params(config)``); ``noise``: the sensors' noise model
    (default ``SensorNoise()``) when ``simulation.law_inputs`` is ``estimated``;
    ``turn_loop``: command bank through the companion's turn-rate loop (``BankOutput``)
    instead of handing the model the turn rate."""
    loop = _ClosedLoop(mission, config, wind or Wind(), airframe=airframe, noise=noise, turn_loop=turn_loop)
    trace = _trace(loop.fly(), loop.legs)
    summary = loop.summary(trace)
    return SimResult(summary=summary, trace=trace, legs=loop.legs, origin=loop.origin,
                     notes=list(loop.sequencer.notes))


class _ClosedLoop:
    """One simulated flight: the mission's legs, the sequencer and the law, what the law is given,
    the true airframe and, with ``turn_loop``, the companion's turn-rate loop."""

    def __init__(self, mission: Mission, config: Config, wind: Wind, *, airframe: ModelParams | None,
                 noise: SensorNoise | None, turn_loop: bool) -> None:
        self.config, self.wind = config, wind
        self.mission = lab_mission(mission, config)
        self.origin, start_point, plan = start_plan(self.mission, config)
        self.legs = list(plan.legs)
        self.state = start_aircraft_state(self.mission, self.legs, config)
        self.sequencer, self.law = make_pilot(self.mission, self.origin, config, start_point, self.state.alt_m)
        self.hold, self.record = wind_hold_of(self.law), WindRecord()
        self.inputs = LawInputs(config.simulation.law_inputs, noise or SensorNoise(), config.simulation.sensor_seed)
        self.params = airframe or model_params(config)
        self.banker = BankOutput(config) if turn_loop else None
        self._complete_at: float | None = None

    def fly(self) -> list[tuple]:
        """Step until complete and settled, the fixed duration, or the time limit: one trace row
        (``TRACE_FIELDS`` but ``path_m``) per step."""
        sim = self.config.simulation
        dt = sim.dt_s
        limit_s = self.mission.duration_s or sim.max_time_s
        rows: list[tuple] = []
        steps = math.ceil(limit_s / dt - 1e-9)
        for k in range(steps + 1):
            t = k * dt
            measured, leg, g = self._tick(t, rows)
            if k == steps:
                break
            if (self.mission.duration_s is None and self._complete_at is not None
                    and t - self._complete_at >= sim.settle_time_s):
                break
            bank = None if self.banker is None else self.banker.bank_rad(t, measured, self.state.bank_rad,
                                                                          g.yaw_rate_rad_s)
            command = Command(turn_rate_rad_s=g.yaw_rate_rad_s, bank_rad=bank, alt_m=leg.alt_m,
                              airspeed_m_s=leg.speed_m_s or self.config.model.cruise_airspeed_m_s)
            self.state = step(self.state, command, self.params, self.wind, dt)
        return rows

    def _tick(self, t: float, rows: list[tuple]) -> tuple[Measured, Leg, Guidance]:
        """Measure, sequence and guide at time ``t`` [s]; the step's trace row into ``rows``."""
        state, wind = self.state, self.wind
        position = PointNE(north_m=state.north_m, east_m=state.east_m)
        measured, wind_estimate = self.inputs.read(t, state, wind)
        ground_speed, course = measured.ground_speed_m_s, measured.course_rad
        self.record.observe(t, wind_estimate, measured.airspeed_m_s)
        leg = self.sequencer.update(position, state.alt_m, t, ground_speed, wind_m_s=wind_estimate, course_rad=course)
        if self.sequencer.finished and self._complete_at is None:
            self._complete_at = t
        nav = NavState(position=position, course_rad=course, ground_speed_m_s=ground_speed,
                       heading_rad=measured.heading_rad, airspeed_m_s=measured.airspeed_m_s, wind_m_s=wind_estimate,
                       roll_rad=state.bank_rad)
        g = self.law(nav, leg, t)
        west = wind_estimate or (math.nan, math.nan)
        rows.append((t, state.north_m, state.east_m, state.alt_m, state.course_rad(wind), state.ground_speed_m_s(wind),
                     g.yaw_rate_rad_s, g.lateral_accel_m_s2, g.xtrack_m, g.along_track_m, leg.index,
                     leg.item_seq, g.vtp.north_m, g.vtp.east_m, float(self.hold is not None and self.hold.holding),
                     west[0], west[1]))
        return measured, leg, g

    def summary(self, trace: dict[str, np.ndarray]) -> dict:
        """The flight's summary (DESIGN.md keys) from its trace."""
        sequencer, wind, banker = self.sequencer, self.wind, self.banker
        metrics = tracking_summary(trace["xtrack_m"], trace["path_m"])
        capture = metrics["capture_step"]  # a step index (the summary's values are float | None)
        summary = {
            "completed": sequencer.complete,
            "legs_total": len(self.legs),
            "legs_completed": sequencer.legs_completed,
            "flight_time_s": round(float(trace["time_s"][-1]), 6),
            **{k: v for k, v in metrics.items() if k != "capture_step"},
            "capture_time_s": None if capture is None else float(trace["time_s"][int(capture)]),
            "waypoints_reached": list(sequencer.reached),
            "waypoints_missed": list(sequencer.missed),
            "jump_capped": sequencer.capped,
            "effort": float(np.sum(trace["lateral_accel_m_s2"] ** 2) * self.config.simulation.dt_s),
            "wind": {"north_m_s": wind.north_m_s, "east_m_s": wind.east_m_s},
            **self.record.summary(self.hold),
            "wind_estimate_error_rms_m_s": _wind_error_rms(trace, wind),
            **self.inputs.summary(),
            "turn_trim": None if banker is None else round(banker.loop.trim, 6),
            "law": self.config.guidance.law,
            "notes": list(sequencer.notes),
        }
        if (plan := airframe_plan_of(self.law)) is not None:
            summary["airframe"] = plan.estimator.summary()
        return summary


def _trace(rows: list[tuple], legs: list[Leg]) -> dict[str, np.ndarray]:
    """The rows as one array per ``TRACE_FIELDS`` name, with ``path_m``: the distance to the
    planned legs' shapes [m]."""
    columns = list(zip(*rows))
    trace = {name: np.asarray(col, dtype=float) for name, col in zip(TRACE_FIELDS, columns)}
    trace["path_m"] = distance_to_path(trace["north_m"], trace["east_m"], planned_shapes(legs))
    return trace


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
