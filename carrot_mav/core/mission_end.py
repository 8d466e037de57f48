"""What the legs do after a mission's last item (DESIGN.md, ArduPlane's AUTO).

- the mission holds its last line leg forever (``hold_last_leg``, the paper's "follow the
  line"): that line again, endless;
- ``end_of_mission`` "rtl": the autopilot's RTL, a line home (none when the last point is home)
  and an endless orbit round it at the last altitude and speed, both marked ``Leg.end`` with the
  item seq one past the last item;
- otherwise an endless clockwise orbit around the last point.

The leg builder (carrot_mav.core.legs) calls ``end_legs`` once the items are used up. Pure: no
clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import replace

from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg import Leg, LegCursor, LegDefaults
from carrot_mav.core.mission import Mission
from carrot_mav.core.shapes import Line, Orbit


def end_legs(mission: Mission, cursor: LegCursor, index: int, last_line: Leg | None,
             home: Callable[[], PointNE], settings: LegDefaults) -> Iterator[Leg]:
    """The legs after the last item, numbered from ``index``; the last one is endless.

    ``last_line``: the last line leg flown (kept only when the mission holds it); ``home()``:
    home in the local plane [m], asked for only by the RTL end."""
    if mission.hold_last_leg and last_line is not None:
        yield replace(last_line, index=index, exit="never", reaches_item=False)
        return
    last_seq = mission.items[-1].seq if mission.items else 0
    if mission.end_of_mission == "rtl":
        yield from (cursor.attach(leg) for leg in _rtl_end(cursor, index, last_seq + 1, home(), settings))
        return
    yield cursor.attach(Leg(index=index, kind="orbit", item_seq=last_seq, alt_m=cursor.alt_m,
                            orbit=Orbit(centre=cursor.point, radius_m=settings.loiter_radius_m, clockwise=True),
                            speed_m_s=cursor.speed_m_s, exit="never", reaches_item=False))


def _rtl_end(cursor: LegCursor, index: int, seq: int, home: PointNE, settings: LegDefaults) -> Iterator[Leg]:
    """The end as ArduPlane's AUTO has it: RTL, a line home (none when the last point is home:
    the last line then leads straight into the loiter), then its loiter."""
    if math.hypot(home.north_m - cursor.point.north_m, home.east_m - cursor.point.east_m) > 1e-6:
        yield Leg(index=index, kind="line", item_seq=seq, alt_m=cursor.alt_m,
                  line=Line(start=cursor.point, end=home), speed_m_s=cursor.speed_m_s,
                  acceptance_radius_m=settings.acceptance_radius_m, reaches_item=False, end=True)
        index += 1
    yield Leg(index=index, kind="orbit", item_seq=seq, alt_m=cursor.alt_m,
              orbit=Orbit(centre=home, radius_m=settings.loiter_radius_m, clockwise=True),
              speed_m_s=cursor.speed_m_s, exit="never", reaches_item=False, end=True)
