"""The fake vehicle's parameters: a small real set, served over the parameter protocol.

Names follow ArduPlane where ArduPlane has the parameter (AIRSPEED_CRUISE, ROLL_LIMIT_DEG,
WP_LOITER_RAD, RTL_ALTITUDE, NAVL1_*, SYSID_THISMAV, SIM_WIND_*); the rest are this
simulator's own. The ``px4`` personality serves PX4's names instead (sitl/px4_params.py):
a ``ParamTable`` is one personality's set and how it becomes a ``Tuning``. Values are
plain floats (all sent as MAV_PARAM_TYPE_REAL32). Units at this edge are the parameter's
own (degrees, metres); ``Tuning`` converts them to SI. Pure: no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from carrot_mav.core.model import Wind


@dataclass(frozen=True, kw_only=True, slots=True)
class ParamSpec:
    """One parameter: default, allowed range (inclusive), unit and meaning."""

    name: str
    default: float
    minimum: float
    maximum: float
    unit: str
    doc: str


def sysid_spec(name: str) -> ParamSpec:
    """The MAVLink system id parameter, by the autopilot's name for it."""
    return ParamSpec(name=name, default=1, minimum=1, maximum=255, unit="",
                     doc="MAVLink system id (takes effect on restart)")


def airspeed_specs(cruise: tuple[str, float, str], low: tuple[str, float], high: tuple[str, float]
                   ) -> tuple[ParamSpec, ...]:
    """The cruise airspeed (name, default, doc) and the limits a speed command may ask for
    (name, default each) [m/s]."""
    def spec(name: str, default: float, doc: str) -> ParamSpec:
        return ParamSpec(name=name, default=default, minimum=5.0, maximum=60.0, unit="m/s", doc=doc)

    return (spec(*cruise), spec(*low, "lowest airspeed a speed command may ask for"),
            spec(*high, "highest airspeed a speed command may ask for"))


def loiter_radius_spec(name: str) -> ParamSpec:
    """The default loiter radius [m], signed: negative = counter-clockwise."""
    return ParamSpec(name=name, default=80.0, minimum=-1000.0, maximum=1000.0, unit="m",
                     doc="loiter radius; negative = counter-clockwise")


SIM_SPECS = (
    ParamSpec(name="SIM_WIND_SPD", default=0.0, minimum=0.0, maximum=40.0, unit="m/s",
              doc="simulated wind speed"),
    ParamSpec(name="SIM_WIND_DIR", default=180.0, minimum=-360.0, maximum=360.0, unit="deg",
              doc="direction the simulated wind blows from"),
    ParamSpec(name="SIM_TURN_EFF", default=1.0, minimum=0.1, maximum=1.0, unit="",
              doc="achieved / ideal coordinated turn rate (personality default)"),
    ParamSpec(name="SIM_GPS_NOISE", default=0.0, minimum=0.0, maximum=50.0, unit="m",
              doc="1-sigma horizontal noise added to reported positions (seeded by --seed)"),
)
"""This simulator's own parameters, the same in every personality."""

_SPECS = (
    sysid_spec("SYSID_THISMAV"),
    *airspeed_specs(("AIRSPEED_CRUISE", 22.0, "cruise airspeed"), ("AIRSPEED_MIN", 12.0), ("AIRSPEED_MAX", 32.0)),
    ParamSpec(name="ROLL_LIMIT_DEG", default=45.0, minimum=5.0, maximum=80.0, unit="deg",
              doc="bank limit"),
    loiter_radius_spec("WP_LOITER_RAD"),
    ParamSpec(name="WP_RADIUS", default=30.0, minimum=1.0, maximum=500.0, unit="m",
              doc="waypoint acceptance radius in AUTO"),
    ParamSpec(name="RTL_ALTITUDE", default=100.0, minimum=-1.0, maximum=5000.0, unit="m",
              doc="RTL altitude above home; -1 = keep the present altitude"),
    ParamSpec(name="NAVL1_PERIOD", default=17.0, minimum=5.0, maximum=60.0, unit="s",
              doc="period of the loiter controller"),
    ParamSpec(name="NAVL1_DAMPING", default=0.75, minimum=0.5, maximum=1.0, unit="",
              doc="damping of the loiter controller"),
    ParamSpec(name="GUID_TIMEOUT", default=1.0, minimum=0.1, maximum=30.0, unit="s",
              doc="yaw-rate setpoint timeout in GUIDED (attitude setpoints: 3 s, as ArduPlane)"),
    *SIM_SPECS,
)

SPECS: dict[str, ParamSpec] = {spec.name: spec for spec in _SPECS}
NAMES: tuple[str, ...] = tuple(spec.name for spec in _SPECS)


@dataclass(frozen=True, kw_only=True, slots=True)
class ParamTable:
    """One personality's parameters: their specs, in serving order; ``tuning`` turns a store
    of them into a ``Tuning``; ``roles`` names the parameter behind each command-line flag
    ("cruise", "wind_speed", "wind_from", "sysid", "turn_efficiency", "acceptance")."""

    specs: tuple[ParamSpec, ...]
    tuning: Callable[[ParamStore], Tuning]
    roles: dict[str, str] = field(default_factory=dict)

    @property
    def by_name(self) -> dict[str, ParamSpec]:
        """Name -> spec."""
        return {spec.name: spec for spec in self.specs}


class ParamStore:
    """Current values, in a fixed order (the index used by PARAM_REQUEST_READ), of one
    ``ParamTable`` (default: the ArduPlane-style set)."""

    def __init__(self, overrides: dict[str, float] | None = None, *, table: ParamTable | None = None) -> None:
        self.table = ARDUPILOT_TABLE if table is None else table
        self._specs = self.table.by_name
        self._names = tuple(spec.name for spec in self.table.specs)
        self._values = {spec.name: float(spec.default) for spec in self.table.specs}
        self.revision = 0
        for name, value in (overrides or {}).items():
            if not self.set(name, value):
                spec = self._specs.get(name)
                if spec is None:
                    raise ValueError(f"unknown parameter {name!r}")
                raise ValueError(f"{name}: must be within [{spec.minimum:g}, {spec.maximum:g}], got {value}")

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __contains__(self, name: object) -> bool:
        return name in self._values

    def __len__(self) -> int:
        return len(self._values)

    def index(self, name: str) -> int:
        """Position of ``name`` in the serving order."""
        return self._names.index(name)

    def items(self) -> list[tuple[str, float]]:
        """(name, value) in the serving order."""
        return [(name, self._values[name]) for name in self._names]

    def tuning(self) -> Tuning:
        """The values as the vehicle uses them."""
        return self.table.tuning(self)

    def set(self, name: str, value: float) -> bool:
        """Set a value; False (nothing changed) for an unknown name or a bad value."""
        spec = self._specs.get(name)
        if spec is None or not isinstance(value, (int, float)) or not math.isfinite(value):
            return False
        if not spec.minimum <= value <= spec.maximum:
            return False
        self._values[name] = float(value)
        self.revision += 1
        return True


@dataclass(frozen=True, kw_only=True, slots=True)
class Tuning:
    """The parameters as the vehicle uses them, in SI units.

    cruise_airspeed_m_s, airspeed_min_m_s, airspeed_max_m_s [m/s]; bank_limit_rad [rad];
    loiter_radius_m [m] (> 0) with loiter_clockwise; acceptance_radius_m [m];
    rtl_alt_m: above home [m] or None (keep altitude); l1_period_s [s]; l1_damping [-];
    yaw_rate_timeout_s [s]; wind; turn_efficiency [-]; gps_noise_m [m];
    offboard_loss_timeout_s: PX4's COM_OF_LOSS_T [s] (the px4 personality only).
    """

    cruise_airspeed_m_s: float
    airspeed_min_m_s: float
    airspeed_max_m_s: float
    bank_limit_rad: float
    loiter_radius_m: float
    loiter_clockwise: bool
    acceptance_radius_m: float
    rtl_alt_m: float | None
    l1_period_s: float
    l1_damping: float
    yaw_rate_timeout_s: float
    wind: Wind
    turn_efficiency: float
    gps_noise_m: float
    offboard_loss_timeout_s: float = 1.0

    @classmethod
    def from_params(cls, params: ParamStore) -> Tuning:
        """The tuning of a store, by its table (see ``ParamStore.tuning``)."""
        return params.tuning()


def tuning_of(params: ParamStore, names: dict[str, str], **own: float | None) -> Tuning:
    """The ``Tuning`` of a store whose parameters behind the shared fields are ``names``
    (field -> parameter: cruise, airspeed_min, airspeed_max, bank_deg, loiter_radius,
    acceptance, l1_period, l1_damping); ``own`` gives the fields a personality derives
    its own way (rtl_alt_m, yaw_rate_timeout_s, ...). The SIM_* parameters give the rest."""
    radius = params[names["loiter_radius"]]
    return Tuning(
        cruise_airspeed_m_s=params[names["cruise"]],
        airspeed_min_m_s=params[names["airspeed_min"]],
        airspeed_max_m_s=params[names["airspeed_max"]],
        bank_limit_rad=math.radians(params[names["bank_deg"]]),
        loiter_radius_m=max(abs(radius), 1.0),
        loiter_clockwise=radius >= 0.0,
        acceptance_radius_m=params[names["acceptance"]],
        l1_period_s=params[names["l1_period"]],
        l1_damping=params[names["l1_damping"]],
        wind=Wind.from_meteo(params["SIM_WIND_SPD"], math.radians(params["SIM_WIND_DIR"])),
        turn_efficiency=params["SIM_TURN_EFF"],
        gps_noise_m=params["SIM_GPS_NOISE"],
        **own,  # type: ignore[arg-type]
    )


_ARDUPILOT_NAMES = {"cruise": "AIRSPEED_CRUISE", "airspeed_min": "AIRSPEED_MIN", "airspeed_max": "AIRSPEED_MAX",
                    "bank_deg": "ROLL_LIMIT_DEG", "loiter_radius": "WP_LOITER_RAD", "acceptance": "WP_RADIUS",
                    "l1_period": "NAVL1_PERIOD", "l1_damping": "NAVL1_DAMPING"}


def _ardupilot_tuning(params: ParamStore) -> Tuning:
    rtl = params["RTL_ALTITUDE"]
    return tuning_of(params, _ARDUPILOT_NAMES, rtl_alt_m=None if rtl < 0.0 else rtl,
                     yaw_rate_timeout_s=params["GUID_TIMEOUT"])


ARDUPILOT_TABLE = ParamTable(
    specs=_SPECS, tuning=_ardupilot_tuning,
    roles={"cruise": "AIRSPEED_CRUISE", "wind_speed": "SIM_WIND_SPD", "wind_from": "SIM_WIND_DIR",
           "sysid": "SYSID_THISMAV", "turn_efficiency": "SIM_TURN_EFF", "acceptance": "WP_RADIUS"})
"""The generic and arduplane personalities' parameters."""
