"""What every lane of a sweep shares, and what a sweep returns: the mission prepared once
(``prepare_flight``: its legs, start state and time steps, checked), every lane's start state
(``start_state``) and the per-lane result (``SweepResult``), for both engines (the numpy loop
of carrot_mav.lab.sweep_numpy and the compiled kernel of carrot_mav.lab.sweep_numba).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.metrics import planned_shapes
from carrot_mav.core.mission import Mission
from carrot_mav.core.strong_wind import ENTER_RATIO as HOLD_RATIO
from carrot_mav.files.config import Config
from carrot_mav.lab.sensors import SensorNoise
from carrot_mav.lab.simulate import lab_mission, model_params, start_aircraft_state, start_plan
from carrot_mav.lab.sweep_lanes import Lane, LaneState, gain_arrays
from carrot_mav.lab.sweep_legs import LegTable
from carrot_mav.lab.sweep_sensors import LaneSensors, start_law_inputs


@dataclass(frozen=True, kw_only=True)
class SweepResult:
    """Per-lane summary arrays (DESIGN.md keys) and, if recorded, the trajectories
    (steps x lanes, NaN once a lane has stopped)."""

    metrics: dict[str, np.ndarray]
    lanes: list[Lane]
    steps: int
    lane_steps: int
    north_m: np.ndarray | None = None
    east_m: np.ndarray | None = None


@dataclass(frozen=True, kw_only=True)
class Flight:
    """What every lane of one mission shares: the legs, the start state, the time steps and
    the sensor stream (None: the law is fed the truth, ``simulation.law_inputs: truth``)."""

    mission: Mission
    legs: list
    table: LegTable
    shapes: list
    s0: object
    start_airspeed_given: bool
    dt: float
    steps: int
    settle_s: float
    fixed_duration: bool
    expected_steps: float
    sensors: LaneSensors | None = None


def prepare_flight(mission: Mission, config: Config, lanes: Sequence[Lane],
                   noise: SensorNoise | None = None) -> Flight:
    """The shared part of a sweep of ``mission`` (the lab's end of mission), checked: a finite
    plan and no lane in a wind the carrot law would hold against. ``noise``: the sensors' noise
    model when ``simulation.law_inputs`` is ``estimated`` (default ``SensorNoise()``, as simulate)."""
    mission = lab_mission(mission, config)
    _, _, plan = start_plan(mission, config)
    if not plan.finite:
        raise ValueError("the mission repeats forever: set sequencer.max_jump_repeats")
    legs = list(plan.legs)
    s0 = start_aircraft_state(mission, legs, config)
    given = mission.start is not None and mission.start.airspeed_m_s is not None
    cruise = config.model.cruise_airspeed_m_s
    _refuse_strong_wind(lanes, legs, s0.airspeed_m_s if given else None, cruise)
    dt = config.simulation.dt_s
    steps = math.ceil((mission.duration_s or config.simulation.max_time_s) / dt - 1e-9)
    sim = config.simulation
    sensors = (LaneSensors(noise or SensorNoise(), sim.sensor_seed, steps) if sim.law_inputs == "estimated"
               else None)
    return Flight(mission=mission, legs=legs, table=LegTable(legs, config.sequencer_settings),
                  shapes=planned_shapes(legs), s0=s0, start_airspeed_given=given, dt=dt, steps=steps,
                  settle_s=config.simulation.settle_time_s, fixed_duration=mission.duration_s is not None,
                  expected_steps=min(steps, max(1.0, _expected_s(legs, config) / dt)), sensors=sensors)


def start_state(flight: Flight, config: Config, lanes: Sequence[Lane]) -> LaneState:
    """Every lane's state before the first step, with its law inputs (``flight.sensors``)."""
    st = LaneState.start(flight.s0, len(lanes), lanes, gain_arrays(lanes), flight.table, config.sequencer_settings,
                         model_params(config), config.model.cruise_airspeed_m_s, flight.dt,
                         start_airspeed_given=flight.start_airspeed_given)
    start_law_inputs(st, flight.sensors)
    return st


def _refuse_strong_wind(lanes: Sequence[Lane], legs, start_airspeed_m_s: float | None, cruise_m_s: float) -> None:
    """The engine does not fly the carrot law's strong-wind hold (carrot_mav.core.strong_wind):
    a lane whose wind could engage it (against its own slowest airspeed) is refused, not flown
    differently from ``simulate``. ``start_airspeed_m_s``: the mission's, None = each lane's cruise."""
    leg_speeds = [leg.speed_m_s for leg in legs if leg.speed_m_s]
    for lane in lanes:
        lane_cruise = cruise_m_s if lane.cruise_airspeed_m_s is None else lane.cruise_airspeed_m_s
        start = lane_cruise if start_airspeed_m_s is None else start_airspeed_m_s
        slowest = min([start, lane_cruise] + leg_speeds)
        if lane.wind.speed_m_s >= HOLD_RATIO * slowest:
            raise ConfigError(f"winds: {lane.wind.speed_m_s:g} m/s reaches {HOLD_RATIO:g} x the slowest airspeed "
                              f"({slowest:g} m/s), where the carrot law holds against the wind; the sweep engine "
                              "does not: simulate it")


def _expected_s(legs, config: Config) -> float:
    """A rough flight time: lines and loiters at cruise speed, plus the settling time."""
    speed = config.model.cruise_airspeed_m_s
    total = config.simulation.settle_time_s
    for leg in legs:
        if leg.line is not None:
            total += leg.line.length_m / speed
        elif leg.exit == "turns":
            total += 2.0 * math.pi * leg.orbit.radius_m * leg.exit_value / speed
        elif leg.exit == "time":
            total += leg.exit_value
    return 1.2 * total
