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

from sitl.params import (
    SIM_SPECS,
    ParamSpec,
    ParamStore,
    ParamTable,
    Tuning,
    airspeed_specs,
    loiter_radius_spec,
    sysid_spec,
    tuning_of,
)

_SPECS = (
    sysid_spec("MAV_SYS_ID"),
    *airspeed_specs(("FW_AIRSPD_TRIM", 15.0, "trim (cruise) airspeed"), ("FW_AIRSPD_MIN", 10.0),
                    ("FW_AIRSPD_MAX", 20.0)),
    ParamSpec(name="FW_R_LIM", default=50.0, minimum=35.0, maximum=65.0, unit="deg", doc="bank limit"),
    loiter_radius_spec("NAV_LOITER_RAD"),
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
    *SIM_SPECS,
)

_PX4_NAMES = {"cruise": "FW_AIRSPD_TRIM", "airspeed_min": "FW_AIRSPD_MIN", "airspeed_max": "FW_AIRSPD_MAX",
              "bank_deg": "FW_R_LIM", "loiter_radius": "NAV_LOITER_RAD", "acceptance": "NAV_ACC_RAD",
              "l1_period": "NPFG_PERIOD", "l1_damping": "NPFG_DAMPING"}


def _px4_tuning(params: ParamStore) -> Tuning:
    loss = params["COM_OF_LOSS_T"]
    return tuning_of(params, _PX4_NAMES, rtl_alt_m=None, yaw_rate_timeout_s=max(loss, 0.1),
                     offboard_loss_timeout_s=loss)


PX4_TABLE = ParamTable(
    specs=_SPECS, tuning=_px4_tuning,
    roles={"cruise": "FW_AIRSPD_TRIM", "wind_speed": "SIM_WIND_SPD", "wind_from": "SIM_WIND_DIR",
           "sysid": "MAV_SYS_ID", "turn_efficiency": "SIM_TURN_EFF", "acceptance": "NAV_ACC_RAD"})
"""The px4 personality's parameters."""
