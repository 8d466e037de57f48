"""The ``px4`` personality's parameters: PX4's names and fixed-wing defaults.

The defaults are those a PX4 SITL fixed-wing reported (AUTOPILOTS.md: NAV_LOITER_RAD 80 m,
FW_R_LIM 50 deg, FW_AIRSPD_TRIM 15 m/s, COM_OF_LOSS_T 1 s, MIS_TKO_LAND_REQ 2 from the
fixed-wing defaults) or PX4's documented defaults (NAV_ACC_RAD, NPFG_PERIOD, NPFG_DAMPING,
FW_AIRSPD_MIN / _MAX). The SIM_* entries are this simulator's own, as in the ArduPlane-style
set. NPFG_PERIOD / NPFG_DAMPING also tune the loiter law that stands in for PX4's loiter
(sitl/nav.py). RTL keeps the altitude it is entered at (PX4 climbs to RTL_RETURN_ALT
only when lower; the fake vehicle starts above it). Pure: no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.model import Wind
from sitl.params import ParamSpec, ParamStore, ParamTable, Tuning

_SPECS = (
    ParamSpec(name="MAV_SYS_ID", default=1, minimum=1, maximum=255, unit="",
              doc="MAVLink system id (takes effect on restart)"),
    ParamSpec(name="FW_AIRSPD_TRIM", default=15.0, minimum=5.0, maximum=60.0, unit="m/s",
              doc="trim (cruise) airspeed"),
    ParamSpec(name="FW_AIRSPD_MIN", default=10.0, minimum=5.0, maximum=60.0, unit="m/s",
              doc="lowest airspeed a speed command may ask for"),
    ParamSpec(name="FW_AIRSPD_MAX", default=20.0, minimum=5.0, maximum=60.0, unit="m/s",
              doc="highest airspeed a speed command may ask for"),
    ParamSpec(name="FW_R_LIM", default=50.0, minimum=35.0, maximum=65.0, unit="deg", doc="bank limit"),
    ParamSpec(name="NAV_LOITER_RAD", default=80.0, minimum=-1000.0, maximum=1000.0, unit="m",
              doc="loiter radius; negative = counter-clockwise"),
    ParamSpec(name="NAV_ACC_RAD", default=10.0, minimum=0.05, maximum=200.0, unit="m",
              doc="waypoint acceptance radius (NPFG's switch distance, if larger, wins)"),
    ParamSpec(name="NPFG_PERIOD", default=10.0, minimum=1.0, maximum=100.0, unit="s",
              doc="period of the lateral path-following loop"),
    ParamSpec(name="NPFG_DAMPING", default=0.7, minimum=0.1, maximum=1.0, unit="", doc="its damping"),
    ParamSpec(name="COM_OF_LOSS_T", default=1.0, minimum=0.0, maximum=60.0, unit="s",
              doc="offboard setpoints older than this count as lost (AUTO.RTL ~0.6 s later)"),
    ParamSpec(name="MIS_TKO_LAND_REQ", default=2, minimum=0, maximum=5, unit="",
              doc="mission feasibility: 0 none, 1 take-off, 2 landing, 3 both required, "
                  "4 both or neither, 5 a landing if there is a take-off"),
    ParamSpec(name="SIM_WIND_SPD", default=0.0, minimum=0.0, maximum=40.0, unit="m/s", doc="simulated wind speed"),
    ParamSpec(name="SIM_WIND_DIR", default=180.0, minimum=-360.0, maximum=360.0, unit="deg",
              doc="direction the simulated wind blows from"),
    ParamSpec(name="SIM_TURN_EFF", default=1.0, minimum=0.1, maximum=1.0, unit="",
              doc="achieved / ideal coordinated turn rate (personality default)"),
    ParamSpec(name="SIM_GPS_NOISE", default=0.0, minimum=0.0, maximum=50.0, unit="m",
              doc="1-sigma horizontal noise added to reported positions (seeded by --seed)"),
)


def _px4_tuning(params: ParamStore) -> Tuning:
    radius = params["NAV_LOITER_RAD"]
    loss = params["COM_OF_LOSS_T"]
    return Tuning(
        cruise_airspeed_m_s=params["FW_AIRSPD_TRIM"],
        airspeed_min_m_s=params["FW_AIRSPD_MIN"],
        airspeed_max_m_s=params["FW_AIRSPD_MAX"],
        bank_limit_rad=math.radians(params["FW_R_LIM"]),
        loiter_radius_m=max(abs(radius), 1.0),
        loiter_clockwise=radius >= 0.0,
        acceptance_radius_m=params["NAV_ACC_RAD"],
        rtl_alt_m=None,
        l1_period_s=params["NPFG_PERIOD"],
        l1_damping=params["NPFG_DAMPING"],
        yaw_rate_timeout_s=max(loss, 0.1),
        wind=Wind.from_meteo(params["SIM_WIND_SPD"], math.radians(params["SIM_WIND_DIR"])),
        turn_efficiency=params["SIM_TURN_EFF"],
        gps_noise_m=params["SIM_GPS_NOISE"],
        offboard_loss_timeout_s=loss,
    )


PX4_TABLE = ParamTable(
    specs=_SPECS, tuning=_px4_tuning,
    roles={"cruise": "FW_AIRSPD_TRIM", "wind_speed": "SIM_WIND_SPD", "wind_from": "SIM_WIND_DIR",
           "sysid": "MAV_SYS_ID", "turn_efficiency": "SIM_TURN_EFF", "acceptance": "NAV_ACC_RAD"})
"""The px4 personality's parameters."""
