"""The companion's watch on the vehicle's mission during a flight: a vehicle restart (its
time_boot_ms starts again, ``link.reboot_count``) and a mission changed under the companion
(carrot_mav.core.mission_watch), and the re-sync after either (carrot_mav.app.mission_guard:
"upload" uploads the mission again, "check" only warns, "none" does nothing).

This module owns what was seen so far (restarts, the last MISSION_CURRENT, the mission ACKs
expected) and the count of re-syncs; what the loop does around them (pausing, asking for the
streams again, taking control again) is carrot_mav.app.companion.
"""

from __future__ import annotations

import logging

from carrot_mav.app.mission_guard import reread_mission, resync_after_restart
from carrot_mav.app.session import RESYNC_TIMEOUT_S
from carrot_mav.core.mission import Mission
from carrot_mav.core.mission_watch import MissionWatch

log = logging.getLogger(__name__)


class MissionSync:
    """Restarts and mission changes seen on one ``Link`` while ``mission`` is flown;
    ``resync`` is ``FlyOptions.resync``."""

    def __init__(self, link, mission: Mission, resync: str) -> None:
        self.link = link
        self.mission = mission
        self.resync = resync
        self.watch = MissionWatch()
        self.watch.expect(link.state.foreign_mission_acks)
        self.resyncs = 0
        self._mission_current = None
        self._reboots_seen = 0

    def restarted(self) -> bool:
        """True once for each vehicle restart the link has seen since the last call."""
        if self.link.reboot_count == self._reboots_seen:
            return False
        self._reboots_seen = self.link.reboot_count
        return True

    def after_restart(self) -> None:
        """Make sure the restarted vehicle still holds the mission (see mission_guard)."""
        keeps_home, has_home_item = self._home_rules()
        if resync_after_restart(self.link, self.mission, self.resync, keeps_home=keeps_home,
                                timeout_s=RESYNC_TIMEOUT_S, has_home_item=has_home_item):
            self.resyncs += 1
        self.watch.expect(self.link.state.foreign_mission_acks)

    def mission_changed(self) -> bool:
        """True when MISSION_CURRENT or a mission ACK not ours says the vehicle's mission changed."""
        current = self.link.latest.get("MISSION_CURRENT")
        acks = self.link.state.foreign_mission_acks
        if current is self._mission_current and acks == self.watch.acks_seen:
            return False
        self._mission_current = current
        return self.watch.observe(total=getattr(current, "total", None),
                                  mission_id=getattr(current, "mission_id", None), foreign_acks=acks)

    def reread(self) -> bool:
        """Read the changed mission again (uploaded again under resync "upload"); False when
        the vehicle no longer holds the mission flown (the flight ends)."""
        log.warning("the vehicle's mission changed (not by this companion): reading it again")
        keeps_home, has_home_item = self._home_rules()
        outcome = reread_mission(self.link, self.mission, self.resync, keeps_home=keeps_home,
                                 timeout_s=RESYNC_TIMEOUT_S, has_home_item=has_home_item)
        self.watch.expect(self.link.state.foreign_mission_acks)
        self._mission_current = self.link.latest.get("MISSION_CURRENT")
        self.resyncs += outcome == "uploaded"
        return outcome != "lost"

    def _home_rules(self) -> tuple[bool, bool]:
        vehicle = self.link.vehicle
        return vehicle is not None and vehicle.keeps_own_home, vehicle is None or vehicle.has_home_item
