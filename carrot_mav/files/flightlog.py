"""The per-step flight log (CSV), written by ``fly``/``demo`` and ``simulate --csv``,
read back by ``carrot-mav plot``.

One row per control step. Each row also carries its leg's geometry (``leg_kind`` and the
``leg_*`` columns), so a log is enough to draw the track against the planned path.
Angles are degrees in the file (an edge), SI elsewhere.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from carrot_mav.core.errors import CarrotMavError
from carrot_mav.core.geo import PointNE
from carrot_mav.core.legs import Leg
from carrot_mav.core.shapes import Line, Orbit

FIELDS = (
    "time_s", "lat_deg", "lon_deg", "alt_m", "north_m", "east_m", "course_deg", "ground_speed_m_s",
    "yaw_rate_cmd_rad_s", "bank_cmd_deg", "lateral_accel_m_s2", "xtrack_m", "along_track_m", "leg",
    "item_seq", "vtp_north_m", "vtp_east_m", "mode", "profile", "leg_kind", "leg_a_north_m",
    "leg_a_east_m", "leg_b_north_m", "leg_b_east_m", "leg_radius_m",
)
_TEXT = {"mode", "profile", "leg_kind"}


def leg_columns(leg: Leg) -> dict[str, Any]:
    """The leg geometry columns: a line from a to b, or an orbit about a (radius < 0 = ccw)."""
    if leg.line is not None:
        a, b, radius = leg.line.start, leg.line.end, 0.0
    else:
        assert leg.orbit is not None
        a = b = leg.orbit.centre
        radius = leg.orbit.radius_m * leg.orbit.direction
    return {"leg_kind": leg.kind, "leg_a_north_m": a.north_m, "leg_a_east_m": a.east_m,
            "leg_b_north_m": b.north_m, "leg_b_east_m": b.east_m, "leg_radius_m": radius}


def _format(value: Any) -> str:
    if isinstance(value, str):
        return value
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    number = float(value)
    if not math.isfinite(number):
        return ""
    return f"{number:.12g}"


class FlightLogWriter:
    """Streams rows to a CSV file (flushed per row, so a killed process keeps its log)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._handle: IO[str] = self.path.open("w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._handle)
        self._writer.writerow(FIELDS)
        self.rows = 0

    def write(self, row: Mapping[str, Any]) -> None:
        """Write one row (missing columns empty) and flush it."""
        self._writer.writerow(_format(row.get(name)) for name in FIELDS)
        self._handle.flush()
        self.rows += 1

    def close(self) -> None:
        """Close the file (again is harmless)."""
        if not self._handle.closed:
            self._handle.close()

    def __enter__(self) -> FlightLogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_flight_log(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a flight log as arrays (numbers as float, NaN where empty; text as str)."""
    source = Path(path)
    try:
        with source.open(newline="", encoding="utf-8") as handle:
            reader = csv.reader(handle)
            header = next(reader, None)
            if header is None or "north_m" not in header or "east_m" not in header:
                raise CarrotMavError(f"{source}: not a carrot-mav flight log (no north_m/east_m header)")
            rows = list(reader)
    except csv.Error as exc:
        raise CarrotMavError(f"{source}:{reader.line_num}: not a readable CSV line ({exc})") from None
    except OSError as exc:
        raise CarrotMavError(f"{source}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise CarrotMavError(f"{source}: not a UTF-8 text file") from None
    columns: dict[str, list] = {name: [] for name in header}
    for line_no, row in enumerate(rows, start=2):
        if len(row) != len(header):
            raise CarrotMavError(f"{source}:{line_no}: {len(row)} fields, the header has {len(header)}")
        for name, value in zip(header, row):
            columns[name].append(value)
    out: dict[str, np.ndarray] = {}
    for name, values in columns.items():
        if name in _TEXT:
            out[name] = np.asarray(values, dtype=str)
            continue
        try:
            out[name] = np.asarray([float(v) if v != "" else math.nan for v in values], dtype=float)
        except ValueError:
            line_no, value = next((n, v) for n, v in enumerate(values, start=2) if not _is_number(v))
            raise CarrotMavError(f"{source}:{line_no}: column {name}: {value[:40]!r} is not a number") from None
    if not len(out["north_m"]):
        raise CarrotMavError(f"{source}: the log has no rows")
    return out


def _is_number(text: str) -> bool:
    try:
        float(text or "nan")
    except ValueError:
        return False
    return True


def shapes_from_log(log: Mapping[str, np.ndarray]) -> list[Line | Orbit]:
    """The distinct leg shapes recorded in a flight log."""
    shapes: list[Line | Orbit] = []
    if "leg_kind" not in log:
        return shapes
    for i in range(len(log["leg_kind"])):
        kind = log["leg_kind"][i]
        a = PointNE(north_m=float(log["leg_a_north_m"][i]), east_m=float(log["leg_a_east_m"][i]))
        if kind == "line":
            shape: Line | Orbit = Line(start=a, end=PointNE(north_m=float(log["leg_b_north_m"][i]),
                                                            east_m=float(log["leg_b_east_m"][i])))
        elif kind == "orbit" and float(log["leg_radius_m"][i]) != 0.0:
            radius = float(log["leg_radius_m"][i])
            shape = Orbit(centre=a, radius_m=abs(radius), clockwise=radius > 0)
        else:
            continue
        if shape not in shapes:
            shapes.append(shape)
    return shapes
