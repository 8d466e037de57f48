"""The autopilot's own modes around the legs the companion flies: its mission mode (the
take-off before them, the landing after them), its RTL and its loiter, and how it numbers
mission items on the wire.

- ArduPilot (and the generic fake vehicle, which uses ArduPlane's numbers): AUTO (10), RTL
  (11), LOITER (12), asked for with MAV_CMD_DO_SET_MODE param1 1, param2 the mode. Item 0
  on the wire is home, so an item's seq on the wire is the file's. After its last item
  ArduPlane's AUTO changes to RTL; the generic vehicle orbits the last point.
- PX4: AUTO.MISSION (main 4, sub 4), AUTO.RTL (4, 5), AUTO.LOITER (4, 3), asked for with
  MAV_CMD_DO_SET_MODE param1 1, param2 the main mode, param3 the sub-mode; the heartbeat
  packs them in custom_mode bits 16-23 / 24-31. Item 0 on the wire is the first mission
  item (no home item), so the wire seq is the file's minus one (carrot_mav.core.numbering).
  After its last item PX4's navigator loiters at the last position setpoint ("Mission
  finished, loitering", mission_base.cpp setEndOfMissionItems) and commander changes AUTO.MISSION
  to AUTO.LOITER (Commander.cpp: "Transition to loiter when the mission is ... finished").

Functions of a link's ``set_mode`` / ``set_px4_mode``; no waits of their own.
"""

from __future__ import annotations

from dataclasses import dataclass

from carrot_mav.core.modes import ArduPlaneMode, Px4AutoSubMode, Px4MainMode, px4_custom_mode
from carrot_mav.mavlink import telemetry

_ARDUPILOT = {"mission": ("AUTO", int(ArduPlaneMode.AUTO)), "rtl": ("RTL", int(ArduPlaneMode.RTL)),
              "loiter": ("LOITER", int(ArduPlaneMode.LOITER))}
_PX4 = {"mission": ("AUTO.MISSION", Px4AutoSubMode.MISSION), "rtl": ("AUTO.RTL", Px4AutoSubMode.RTL),
        "loiter": ("AUTO.LOITER", Px4AutoSubMode.LOITER)}


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionModes:
    """One autopilot's mission, RTL and loiter modes ("mission", "rtl", "loiter").

    px4: PX4's encoding (main and sub-mode) and numbering (no home item on the wire);
    own_end: what its mission mode does after the last item (carrot_mav.core.lifecycle.AUTOPILOT_ENDS).
    """

    px4: bool
    own_end: str

    def name(self, mode: str) -> str:
        """The autopilot's name of ``mode``: "AUTO", "AUTO.MISSION", "RTL", ..."""
        return (_PX4 if self.px4 else _ARDUPILOT)[mode][0]

    def custom_mode(self, mode: str) -> int:
        """The heartbeat's ``custom_mode`` in ``mode``."""
        if self.px4:
            return px4_custom_mode(Px4MainMode.AUTO, _PX4[mode][1])
        return _ARDUPILOT[mode][1]

    def is_in(self, custom_mode: int | None, mode: str) -> bool:
        """The heartbeat's ``custom_mode`` (None: unknown) is ``mode``."""
        return custom_mode is not None and int(custom_mode) == self.custom_mode(mode)

    def enter(self, link, mode: str) -> None:
        """Ask for ``mode`` (the link's bounded DO_SET_MODE: ProtocolError if refused)."""
        if self.px4:
            link.set_px4_mode(Px4MainMode.AUTO, _PX4[mode][1])
        else:
            link.set_mode(_ARDUPILOT[mode][1])

    def wire_seq(self, seq: int) -> int:
        """An item's seq on the wire, for its seq in the file (home = 0)."""
        return seq - 1 if self.px4 else seq

    def file_seq(self, wire_seq: int) -> int:
        """An item's seq in the file (home = 0), for its seq on the wire."""
        return wire_seq + 1 if self.px4 else wire_seq


def mission_modes_for(vehicle: telemetry.VehicleInfo) -> MissionModes:
    """PX4's modes for a PX4 heartbeat, ArduPilot's otherwise (RTL at the end for ArduPilot
    itself, the orbit of the last point for any other autopilot)."""
    if vehicle.autopilot is telemetry.AutopilotKind.PX4:
        return MissionModes(px4=True, own_end="loiter")
    return MissionModes(px4=False, own_end="rtl" if vehicle.autopilot is telemetry.AutopilotKind.ARDUPILOT else "orbit")
