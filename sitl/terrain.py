"""The ground under the fake vehicle, for altitudes given above terrain (frames 10 / 11).

Flat at home's altitude unless the vehicle is given a terrain grid (``--terrain FILE``):
heights above mean sea level on a square grid centred on home, read from a text file:

    # comments and blank lines are skipped
    spacing_m 100
    584 584 590 600        <- the southernmost row, west to east
    584 586 600 620
    ...                    <- the northernmost row last

Between the grid points the height is interpolated bilinearly; beyond the grid, the
nearest edge's height holds. Only terrain-relative altitude targets use it (the aircraft
touches down at home's height). Pure, apart from ``load_terrain`` reading the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True, kw_only=True, slots=True)
class Terrain:
    """Ground heights AMSL [m]: ``rows`` (south to north) of equal length (west to east),
    ``spacing_m`` apart, centred on home; no rows = flat at ``flat_alt_m``."""

    flat_alt_m: float
    spacing_m: float = 1.0
    rows: tuple[tuple[float, ...], ...] = ()

    def __post_init__(self) -> None:
        if self.rows and (self.spacing_m <= 0 or len({len(r) for r in self.rows}) != 1 or not self.rows[0]):
            raise ValueError("a terrain grid needs spacing_m > 0 and rows of one length")
        if not all(math.isfinite(h) for r in self.rows for h in r) or not math.isfinite(self.flat_alt_m):
            raise ValueError("terrain heights must be finite")

    def height_amsl_m(self, north_m: float, east_m: float) -> float:
        """The ground's height above mean sea level [m] at a point north / east of home [m]."""
        if not self.rows:
            return self.flat_alt_m
        i = _index(north_m, self.spacing_m, len(self.rows))
        j = _index(east_m, self.spacing_m, len(self.rows[0]))
        i0 = min(int(i), max(len(self.rows) - 2, 0))
        j0 = min(int(j), max(len(self.rows[0]) - 2, 0))
        fi, fj = i - i0, j - j0

        def at(a: int, b: int) -> float:
            return self.rows[min(a, len(self.rows) - 1)][min(b, len(self.rows[0]) - 1)]

        south = at(i0, j0) * (1 - fj) + at(i0, j0 + 1) * fj
        north = at(i0 + 1, j0) * (1 - fj) + at(i0 + 1, j0 + 1) * fj
        return south * (1 - fi) + north * fi


def _index(offset_m: float, spacing_m: float, count: int) -> float:
    """Fractional grid index of an offset from the centre, held within the grid."""
    return min(max(offset_m / spacing_m + (count - 1) / 2.0, 0.0), float(count - 1))


def load_terrain(path: Path, home_alt_m: float) -> Terrain:
    """The grid in ``path`` (see the module docstring); ValueError naming the line when bad."""
    spacing: float | None = None
    rows: list[tuple[float, ...]] = []
    for number, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        try:
            if spacing is None:
                key, value = line.split()
                if key != "spacing_m":
                    raise ValueError("the first line must be 'spacing_m S'")
                spacing = float(value)
            else:
                rows.append(tuple(float(v) for v in line.replace(",", " ").split()))
        except ValueError as exc:
            raise ValueError(f"{path}:{number}: {exc}") from None
    if spacing is None or not rows:
        raise ValueError(f"{path}: no grid (a 'spacing_m S' line, then rows of heights)")
    return Terrain(flat_alt_m=home_alt_m, spacing_m=spacing, rows=tuple(rows))
