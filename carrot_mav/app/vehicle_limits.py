"""The autopilot's own bank limit, read before a flight, so that the law plans its turns with
the bank the aircraft will really be allowed (issue 13: the airframe's limits from its
parameters, never assumed).

ArduPlane keeps it in ROLL_LIMIT_DEG (degrees; before 4.5, LIM_ROLL_CD in centidegrees), PX4
in FW_R_LIM (degrees). ``with_vehicle_bank_limit`` reads it (bounded: a vehicle that does not
answer costs at most ``PARAM_TIMEOUT_S`` per name) and flies with the smaller of it and the
config's ``guidance.bank_limit_deg``: planning with more bank than the autopilot gives makes
every turn wider than planned, and a lower config limit is the user's own choice. A value
outside (``MIN_BANK_DEG``, ``MAX_BANK_DEG``] is not believed (a note says so). The generic
vehicle names no such parameter: the config's limit is used as it is.
"""

from __future__ import annotations

import logging
from dataclasses import replace

from carrot_mav.files.config import Config
from carrot_mav.mavlink.telemetry import AutopilotKind
from carrot_mav.mavlink.vehicle_params import read_param

log = logging.getLogger("carrot_mav.fly")

BANK_LIMIT_PARAMS: dict[AutopilotKind, tuple[tuple[str, float], ...]] = {
    AutopilotKind.ARDUPILOT: (("ROLL_LIMIT_DEG", 1.0), ("LIM_ROLL_CD", 0.01)),
    AutopilotKind.PX4: (("FW_R_LIM", 1.0),),
}
"""Per flight stack, the parameters that hold the bank limit, in the order asked, with the
factor that turns each into degrees."""
MIN_BANK_DEG, MAX_BANK_DEG = 5.0, 80.0
"""A bank limit read from the vehicle is believed within (MIN_BANK_DEG, MAX_BANK_DEG] [deg]."""
PARAM_TIMEOUT_S = 1.5
"""Wall seconds the vehicle has to answer each parameter read."""


def read_bank_limit_deg(link, vehicle, *, timeout_s: float = PARAM_TIMEOUT_S) -> tuple[float | None, str | None]:
    """(the vehicle's bank limit [deg] or None, the parameter it came from or a note why not)."""
    names = BANK_LIMIT_PARAMS.get(vehicle.autopilot, ())
    if not names:
        return None, None
    for name, factor in names:
        value = read_param(link, name, timeout_s=timeout_s, tries=2)
        if value is None:
            continue
        degrees = value * factor
        if not MIN_BANK_DEG < degrees <= MAX_BANK_DEG:
            return None, (f"the vehicle's {name} ({value:g}) is not a bank limit in ({MIN_BANK_DEG:g}, "
                          f"{MAX_BANK_DEG:g}] deg: planning with the config's")
        return degrees, name
    asked = " or ".join(name for name, _ in names)
    return None, f"the vehicle did not give its {asked}: planning with the config's bank limit"


def with_vehicle_bank_limit(link, vehicle, config: Config, *,
                            timeout_s: float = PARAM_TIMEOUT_S) -> tuple[Config, dict, list[str]]:
    """(``config`` with ``guidance.bank_limit_deg`` lowered to the vehicle's when that is smaller,
    the summary fields ``vehicle_bank_limit_deg`` (read, or None) and ``bank_limit_deg`` (flown
    with), notes for the summary)."""
    configured = config.guidance.bank_limit_deg
    value, source = read_bank_limit_deg(link, vehicle, timeout_s=timeout_s)
    notes: list[str] = []
    if value is None:
        if source is not None:
            log.warning("%s", source)
            notes.append(source)
        return config, {"vehicle_bank_limit_deg": None, "bank_limit_deg": configured}, notes
    fields = {"vehicle_bank_limit_deg": round(value, 6), "bank_limit_deg": min(configured, value)}
    if value >= configured:
        return config, fields, notes
    note = (f"the vehicle's {source} is {value:g} deg, below the config's bank limit {configured:g} deg: "
            f"turns planned and commanded with {value:g} deg")
    log.info("%s", note)
    notes.append(note)
    return replace(config, guidance=replace(config.guidance, bank_limit_deg=value)), fields, notes
