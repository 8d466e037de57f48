"""Reading and writing mission files: ``QGC WPL`` text, QGroundControl ``.plan`` JSON and
the project's own YAML (format in missions/README.md).

Every reader returns a ``Mission`` whose item index equals its seq, item 0 being home,
and raises only ``MissionFileError`` (naming the file and the line or item) whatever
bytes it is given. Every writer's output reads back to equal items. The formats live
in ``carrot_mav.missionfiles``; this module is the public face.
"""

from __future__ import annotations

import os
from pathlib import Path

from carrot_mav.core.errors import MissionFileError
from carrot_mav.core.mission import Mission
from carrot_mav.files.mission_common import MAX_FILE_BYTES, MAX_ITEMS, decode_text, fail
from carrot_mav.files.plan import loads_plan
from carrot_mav.files.plan_write import dumps_plan
from carrot_mav.files.wpl import dumps_wpl, loads_wpl
from carrot_mav.files.yaml_format import dumps_yaml, loads_yaml

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_ITEMS",
    "MissionFileError",
    "detect_format",
    "dropped_by_format",
    "dumps_plan",
    "dumps_wpl",
    "dumps_yaml",
    "load_mission",
    "loads_mission",
    "loads_plan",
    "loads_wpl",
    "loads_yaml",
    "save_mission",
]

_LOADERS = {"wpl": loads_wpl, "plan": loads_plan, "yaml": loads_yaml}
_WRITERS = {"wpl": dumps_wpl, "plan": dumps_plan, "yaml": dumps_yaml}
_EXTENSIONS = {".plan": "plan", ".yaml": "yaml", ".yml": "yaml", ".waypoints": "wpl", ".txt": "wpl"}


def detect_format(text: str, source: str) -> str:
    """``"wpl"``, ``"plan"`` or ``"yaml"`` for a file's text and name.

    A ``.yaml``/``.yml``/``.plan`` name decides; otherwise the content does (a
    ``QGC WPL`` header, or a JSON object), then a ``.txt``/``.waypoints`` name.
    """
    by_name = _EXTENSIONS.get(Path(source).suffix.lower())
    if by_name in ("yaml", "plan"):
        return by_name
    head = text.lstrip("\ufeff \t\r\n")
    if head.startswith("QGC WPL"):
        return "wpl"
    if head.startswith("{"):
        return "plan"
    if by_name is not None:
        return by_name
    fail("cannot tell the mission format: expected a 'QGC WPL 110' header, a .plan JSON object, "
         "or a .yaml/.yml file name", source)


def loads_mission(data: str | bytes, source: str = "<string>") -> Mission:
    """Read a mission of any supported format from text or bytes."""
    text = decode_text(data, source)
    return _LOADERS[detect_format(text, source)](text, source)


def _read_bytes(path: Path) -> bytes:
    try:
        with path.open("rb") as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the name
        fail(f"cannot read the file: {getattr(exc, 'strerror', None) or exc}", str(path))
    if len(data) > MAX_FILE_BYTES:
        fail(f"file is too large (over {MAX_FILE_BYTES} bytes)", str(path))
    return data


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read a mission file; the format comes from its content and extension."""
    path = Path(path)
    return loads_mission(_read_bytes(path), str(path))


_CARRIES_FENCE = frozenset({"plan", "yaml"})
"""The formats that hold a geofence and rally points."""


def _count(number: int, name: str) -> str:
    return f"{number} {name}{'' if number == 1 else 's'}"


def dropped_by_format(mission: Mission, path: str | os.PathLike[str]) -> list[str]:
    """What of ``mission`` a file named ``path`` cannot hold ([] = nothing): a ``QGC WPL``
    file has no place for a geofence or rally points (a `.plan` and our YAML have)."""
    if _EXTENSIONS.get(Path(path).suffix.lower()) in _CARRIES_FENCE:
        return []
    dropped = []
    fence = mission.fence
    if fence is not None and not fence.empty:
        zones = [_count(sum(p.inclusion == inc for p in fence.polygons), f"{kind} polygon")
                 for inc, kind in ((True, "inclusion"), (False, "exclusion"))]
        zones += [_count(sum(c.inclusion == inc for c in fence.circles), f"{kind} circle")
                  for inc, kind in ((True, "inclusion"), (False, "exclusion"))]
        shown = [zone for zone in zones if not zone.startswith("0 ")]
        if fence.breach_return is not None:
            shown.append("a breach return point")
        dropped.append(f"the geofence ({', '.join(shown)})")
    if mission.rally_points:
        dropped.append(_count(len(mission.rally_points), "rally point"))
    return dropped


def save_mission(mission: Mission, path: str | os.PathLike[str]) -> list[str]:
    """Write a mission; the format comes from the extension (.plan, .waypoints/.txt, .yaml/.yml).
    Returns what the format could not hold (``dropped_by_format``) for the caller to say."""
    path = Path(path)
    kind = _EXTENSIONS.get(path.suffix.lower())
    if kind is None:
        fail("unknown mission file extension (use .plan, .waypoints, .txt, .yaml or .yml)", str(path))
    text = _WRITERS[kind](mission)
    try:
        with path.open("w", encoding="utf-8", newline="") as stream:
            stream.write(text)
    except (OSError, ValueError) as exc:
        fail(f"cannot write the file: {getattr(exc, 'strerror', None) or exc}", str(path))
    return dropped_by_format(mission, path)
