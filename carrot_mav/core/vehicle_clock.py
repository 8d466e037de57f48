"""The vehicle's clock as its messages show it (``time_boot_ms``): new, old, a jump, a restart.

``VehicleClock`` is fed each timestamped message's boot time [s] and the wall time [s] it
was read at (both passed in: no clock is read here) and says what the boot time is:

- ``NEW``: later than the newest one, by no more than could have passed: at most
  ``max_rate`` vehicle seconds per wall second since the newest (a fake vehicle's
  ``--speedup`` runs its clock faster than the wall) plus ``slack_s``;
- ``OLD``: not later than the newest (a duplicate or a reordered packet);
- ``JUMP``: later than could have passed. The newest boot time is not moved, so the next
  ordinary sample is ``NEW`` again. ``jump_confirm`` jumped samples in a row that go on from one
  another make the jump the new time base (a vehicle whose clock really moved on): the clock
  shifts ``continuous_s`` so that the jump is not counted as time flown;
- ``RESTART``: the boot time started again (a reboot): it went back by more than
  ``REBOOT_BACKSTEP_S`` to under half its newest value, to no more than the vehicle could
  have counted since the newest sample was read, and ``confirm`` samples in a row go on
  from it (the first ones answer ``PENDING``). One old or forged small boot time is not a
  restart.

``continuous_s(boot_s)`` is a time that never restarts: boot time plus the boot times lost
at restarts, less confirmed jumps. ``lag_s`` tells how late a sample is by the vehicle's
own clock: its boot time less its wall read time, against the largest such lead among the
last ``lead_window`` samples (a vehicle clock runs at least as fast as the wall, so a
fresh sample never has a smaller lead than an earlier fresh one; a sample that sat in a
buffer does). The window counts samples, so it keeps its reference across a silence.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import Enum

REBOOT_BACKSTEP_S = 1.0
"""A restart's boot time is more than this [s] behind the newest one (and under half of it)."""


class Tick(str, Enum):
    """What one boot time is (see the module docstring)."""

    NEW = "new"
    OLD = "old"
    JUMP = "jump"
    PENDING = "pending"
    RESTART = "restart"


@dataclass(frozen=True, kw_only=True, slots=True)
class ClockLimits:
    """How far the vehicle's clock may move.

    max_rate: vehicle seconds per wall second at most (>= 1; a fake vehicle's speed-up)
    slack_s: allowance on top of that for delivery jitter [s], >= 0
    confirm: samples in a row that confirm a restart, >= 1
    jump_confirm: samples in a row that make a jump the new time base, >= 1
    lead_window: samples over which the freshest lead is kept (``lag_s``), >= 1
    """

    max_rate: float = 200.0
    slack_s: float = 2.0
    confirm: int = 2
    jump_confirm: int = 20
    lead_window: int = 20

    def __post_init__(self) -> None:
        if not (self.max_rate >= 1.0 and self.slack_s >= 0.0 and self.confirm >= 1 and self.jump_confirm >= 1
                and self.lead_window >= 1):
            raise ValueError("max_rate >= 1, slack_s >= 0, confirm, jump_confirm and lead_window >= 1")


class VehicleClock:
    """One vehicle's boot clock, fed (boot time, wall time) pairs in the order they were read."""

    def __init__(self, limits: ClockLimits | None = None) -> None:
        self.limits = limits if limits is not None else ClockLimits()
        self.newest: tuple[float, float] | None = None
        """(boot time, wall time) of the newest ``NEW`` sample."""
        self.offset_s = 0.0
        """Added to boot times by ``continuous_s``: boot times lost at restarts, less jumps."""
        self.restarts = 0
        self.jumps = 0
        self._candidate: tuple[str, float, float, int] | None = None  # (kind, boot, wall, seen)
        self._leads: deque[float] = deque(maxlen=self.limits.lead_window)

    def observe(self, boot_s: float, wall_s: float) -> Tick:
        """Classify ``boot_s`` [s] read at ``wall_s`` [s], and remember it."""
        tick = self._classify(boot_s, wall_s)
        if tick in (Tick.NEW, Tick.RESTART):
            self.newest = (boot_s, wall_s)
        if tick is not Tick.JUMP and tick is not Tick.PENDING:
            self._leads.append(boot_s - wall_s)
        return tick

    def continuous_s(self, boot_s: float) -> float:
        """``boot_s`` on a clock that never restarts or jumps [s]."""
        return boot_s + self.offset_s

    def lag_s(self, boot_s: float, wall_s: float) -> float:
        """How late [s] a sample of ``boot_s`` read at ``wall_s`` is, against the freshest
        recent one (0 for a fresh sample; see the module docstring)."""
        if not self._leads:
            return 0.0
        return max(0.0, max(self._leads) - (boot_s - wall_s))

    def _classify(self, boot_s: float, wall_s: float) -> Tick:
        if self.newest is None:
            return Tick.NEW
        last_boot, last_wall = self.newest
        reach = self.limits.max_rate * max(0.0, wall_s - last_wall) + self.limits.slack_s
        if boot_s > last_boot:
            if boot_s - last_boot <= reach:
                self._candidate = None
                return Tick.NEW
            return self._pending("jump", boot_s, wall_s, last_boot)
        restart = boot_s < last_boot - REBOOT_BACKSTEP_S and boot_s < 0.5 * last_boot and boot_s <= reach
        if restart or (self._candidate is not None and self._candidate[0] == "restart"):
            return self._pending("restart", boot_s, wall_s, last_boot) if boot_s < last_boot else Tick.OLD
        return Tick.OLD

    def _pending(self, kind: str, boot_s: float, wall_s: float, last_boot_s: float) -> Tick:
        """A jump or a restart, confirmed once ``confirm`` samples in a row go on from one another."""
        seen = 1
        if self._candidate is not None and self._candidate[0] == kind:
            _, c_boot, c_wall, c_seen = self._candidate
            reach = self.limits.max_rate * max(0.0, wall_s - c_wall) + self.limits.slack_s
            if c_boot < boot_s <= c_boot + reach:
                seen = c_seen + 1
            elif boot_s <= c_boot:
                return Tick.OLD if kind == "restart" else Tick.JUMP
        self._candidate = (kind, boot_s, wall_s, seen)
        if seen < (self.limits.confirm if kind == "restart" else self.limits.jump_confirm):
            return Tick.PENDING if kind == "restart" else Tick.JUMP
        self._candidate = None
        if kind == "restart":
            self.restarts += 1
            self.offset_s += last_boot_s
            self._leads.clear()
            return Tick.RESTART
        self.jumps += 1
        self.offset_s -= boot_s - last_boot_s
        self.newest = (boot_s, wall_s)
        self._leads.clear()
        return Tick.NEW
