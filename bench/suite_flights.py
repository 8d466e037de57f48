"""What the suite benchmarks share: laying config overrides over each other and the wind rule.

A flight is flown only while the wind is below ``WIND_FRACTION`` of the mission's slowest
airspeed (cruise, its DO_CHANGE_SPEED items, its start airspeed); stronger winds are skipped
and counted by the scripts that use this (bench/adaptive_conditions.py, bench/tuning_table.py).
"""

from __future__ import annotations

from carrot_mav.core.mission import Mission
from carrot_mav.core.model import Wind

WIND_FRACTION = 0.95
DO_CHANGE_SPEED = 178


def merged(a: dict, b: dict) -> dict:
    """Config overrides ``a`` with ``b`` laid over them, section by section."""
    out = {k: dict(v) for k, v in a.items()}
    for k, v in b.items():
        out.setdefault(k, {}).update(v)
    return out


def slowest_airspeed(mission: Mission, cruise: float) -> float:
    """The slowest airspeed the mission flies [m/s]: cruise, its speed changes, its start."""
    speeds = [cruise] + [float(i.param2) for i in mission.items
                         if int(i.command) == DO_CHANGE_SPEED and i.param2 > 0]
    if mission.start is not None and mission.start.airspeed_m_s is not None:
        speeds.append(mission.start.airspeed_m_s)
    return min(speeds)


def wind_flown(mission: Mission, wind: Wind, cruise: float) -> bool:
    """True when the wind is weak enough for the mission to be flown in it."""
    return wind.speed_m_s < WIND_FRACTION * slowest_airspeed(mission, cruise)
