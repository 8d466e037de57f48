"""The planned legs of the vectorised sweep as arrays indexed by leg number (``LegTable``):
each line's geometry, the turn into the next line and its anticipation cap, the orbit a line
leads into, each orbit's circle and loiter-exit bearing; the exit condition as an integer
(``EXIT_CODES``). Shared by every lane (carrot_mav.lab.sweep_lanes).
"""

from __future__ import annotations

import math

import numpy as np

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.leg_geometry import anticipation_cap_m, loiter_exit_bearing, orbit_follows

EXIT_CODES = {"end": 0, "turns": 1, "time": 2, "alt": 3, "never": 4}
"""A leg's exit condition (``Leg.exit``) as the integer ``LegTable.exit`` holds."""



class LegTable:
    """The planned legs as arrays indexed by leg number."""

    def __init__(self, legs, settings) -> None:
        n = len(legs)
        def f() -> np.ndarray:
            return np.zeros(n)

        self.n = n
        self.is_line = np.array([leg.line is not None for leg in legs])
        self.a_n, self.a_e, self.b_n, self.b_e = f(), f(), f(), f()
        self.length, self.theta, self.cos, self.sin = f(), f(), f(), f()
        self.c_n, self.c_e, self.radius, self.dir = f(), f(), f(), f()
        self.acc, self.alt, self.speed = f(), f(), f()
        self.exit = np.array([EXIT_CODES[leg.exit] for leg in legs])
        self.exit_value = np.array([leg.exit_value for leg in legs])
        self.turn_tan = f()  # tan(min(turn, cap) / 2) into the next line leg, 0 if none
        self.turn_tan_full = np.ones(n)  # tan(turn / 2)
        self.cap = f()  # leg_geometry.anticipation_cap_m
        self.next_theta = f()
        self.entry = np.zeros(n, dtype=bool)  # next leg is this item's orbit
        self.entry_r = f()
        self.exit_bearing = np.full(n, np.nan)  # loiter_exit_alignment target, NaN = none
        for i, leg in enumerate(legs):
            self.alt[i] = leg.alt_m
            self.speed[i] = leg.speed_m_s or 0.0
            self.acc[i] = leg.acceptance_radius_m
            nxt = legs[i + 1] if i + 1 < n else None
            if leg.line is not None:
                self._line_row(i, leg, nxt, settings)
            else:
                self._orbit_row(i, leg, nxt)

    def _line_row(self, i: int, leg, nxt, settings) -> None:
        """Row ``i`` for a line leg: its geometry, the turn into the next line, the orbit it leads into."""
        ln = leg.line
        self.a_n[i], self.a_e[i], self.b_n[i], self.b_e[i] = (ln.start.north_m, ln.start.east_m,
                                                              ln.end.north_m, ln.end.east_m)
        self.length[i], self.theta[i] = ln.length_m, ln.bearing_rad
        self.cos[i], self.sin[i] = math.cos(ln.bearing_rad), math.sin(ln.bearing_rad)
        self.cap[i] = anticipation_cap_m(leg, nxt)
        if nxt is not None and nxt.line is not None and nxt.line.length_m >= 1e-6:
            full = abs(wrap_pi(nxt.line.bearing_rad - ln.bearing_rad))
            turn = min(full, settings.anticipation_max_turn_rad)
            self.turn_tan[i] = math.tan(turn / 2.0)
            self.turn_tan_full[i] = math.tan(full / 2.0)
            self.next_theta[i] = nxt.line.bearing_rad
        if orbit_follows(leg, nxt):
            self.entry[i] = True
            self.c_n[i], self.c_e[i] = nxt.orbit.centre.north_m, nxt.orbit.centre.east_m
            self.entry_r[i] = nxt.orbit.radius_m

    def _orbit_row(self, i: int, leg, nxt) -> None:
        """Row ``i`` for an orbit leg: its circle and the loiter-exit bearing toward the next leg."""
        o = leg.orbit
        self.c_n[i], self.c_e[i], self.radius[i], self.dir[i] = (o.centre.north_m, o.centre.east_m,
                                                                 o.radius_m, o.direction)
        bearing = loiter_exit_bearing(o, nxt)
        if bearing is not None:
            self.exit_bearing[i] = bearing
