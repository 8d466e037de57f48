"""The vehicle's own mission, flown as the vehicle would fly it.

A mission downloaded from an ArduPilot vehicle is in the form ArduPlane stores it
(``carrot_mav.mavlink.kept_params``): a LOITER_TIME's radius is only a direction (read back
as -1 or 1), a LOITER_TURNS radius is packed, and ArduPlane's AUTO flies a loiter at its
default radius, the WP_LOITER_RAD parameter, whenever it keeps no radius or one of 1 m or
less (``kept_params.flown_loiter_radius``). Flown as read, such an item would be a 1 m
orbit. ``as_vehicle_flies`` reads WP_LOITER_RAD from the vehicle (bounded; when it does not
answer, the config's default loiter radius, with a note) and gives those items the radius
the vehicle would fly. The result is a ``HeldMission``: its items as flown, its
``held_items`` as the vehicle holds them, which is what a later read-back is compared with
(``held_items``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, fields

from carrot_mav.core.mission import Mission, MissionItem
from carrot_mav.core.mission_ranges import MAX_RADIUS_M
from carrot_mav.mavlink.kept_params import as_flown, flown_loiter_radius, uses_default_radius
from carrot_mav.mavlink.telemetry import AutopilotKind
from carrot_mav.mavlink.vehicle_params import read_param

log = logging.getLogger("carrot_mav.fly")

LOITER_RADIUS_PARAM = "WP_LOITER_RAD"
"""ArduPlane's default loiter radius [m], signed: negative = counter-clockwise."""
PARAM_TIMEOUT_S = 3.0
"""Wall seconds the vehicle has to answer the parameter read."""


@dataclass(frozen=True, kw_only=True, slots=True)
class HeldMission(Mission):
    """A vehicle's mission whose ``items`` are as the vehicle flies them and whose
    ``held_items`` are as it holds them (what a read-back gives)."""

    held_items: tuple[MissionItem, ...] = ()


def held_items(mission: Mission) -> tuple[MissionItem, ...]:
    """The items a read-back of ``mission`` from the vehicle should give."""
    if isinstance(mission, HeldMission) and mission.held_items:
        return mission.held_items
    return mission.items


def _vehicle_radius(link, timeout_s: float) -> float | None:
    value = read_param(link, LOITER_RADIUS_PARAM, timeout_s=timeout_s)
    if value is not None and abs(value) > MAX_RADIUS_M:
        log.warning("%s %g m is beyond %g m: not used", LOITER_RADIUS_PARAM, value, MAX_RADIUS_M)
        return None
    return value


def _seqs(seqs: list[int]) -> str:
    return f"item{'s' if len(seqs) > 1 else ''} {', '.join(str(s) for s in seqs)}"


def as_vehicle_flies(link, vehicle, mission: Mission, default_radius_m: float, *,
                     timeout_s: float = PARAM_TIMEOUT_S) -> Mission:
    """``mission`` (downloaded from ``vehicle``, home first) with its loiters at the radius the
    vehicle flies them (module docstring); as it is for a vehicle other than ArduPilot or a
    mission without such a loiter. ``default_radius_m`` (> 0): the config's, used when the
    vehicle does not give its WP_LOITER_RAD."""
    if vehicle.autopilot is not AutopilotKind.ARDUPILOT:
        return mission
    seqs = [item.seq for item in mission.items[1:] if uses_default_radius(item)]
    if not seqs:
        return mission
    value = _vehicle_radius(link, timeout_s)
    radius = default_radius_m if value is None else value
    flown = [as_flown(item, radius) for item in mission.items]
    size = abs(flown_loiter_radius(mission.items[seqs[0]], radius) or radius)
    if value is None:
        note = (f"{_seqs(seqs)}: the vehicle keeps no radius for {'them' if len(seqs) > 1 else 'it'} and did not "
                f"give its {LOITER_RADIUS_PARAM}: flown at the config's loiter radius, {size:g} m")
    else:
        note = (f"{_seqs(seqs)}: the vehicle keeps no radius for {'them' if len(seqs) > 1 else 'it'}: flown at "
                f"{size:g} m, as its AUTO would ({LOITER_RADIUS_PARAM} {value:g} m)")
    log.warning("vehicle mission: %s", note)
    own = {f.name: getattr(mission, f.name) for f in fields(Mission)}
    own.update(items=tuple(flown), notes=(*mission.notes, note))
    return HeldMission(**own, held_items=mission.items)
