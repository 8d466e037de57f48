"""A mission file's geofence and rally points on the way to and from the vehicle, for
``upload``, ``fly --upload`` and ``download``.

Summary keys (one meaning everywhere): ``fence_items`` / ``rally_items`` = how many fence /
rally items were sent, or None when none were (the file has no fence / no rally points, so
the vehicle's own list was left as it was, or the mission before them failed);
``fence_verified`` / ``rally_verified`` = the read-back means the same (None when not sent).
``download`` uses ``fence_items`` / ``rally_items`` for the items read (None when the
vehicle's list could not be read; ``warnings`` says why).
"""

from __future__ import annotations

import logging
import sys

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.geofence import GeoFence, RallyPoint
from carrot_mav.core.mission import Mission
from carrot_mav.mavlink.fence_items import fence_items
from carrot_mav.mavlink.fence_transfer import download_fence_and_rally, upload_fence_and_rally

log = logging.getLogger(__name__)

NOT_SENT = {"fence_items": None, "fence_verified": None, "rally_items": None, "rally_verified": None}
"""The summary fields before (or without) a fence / rally upload."""


def send_fence_and_rally(link, mission: Mission, timeout_s: float) -> dict:
    """Upload and verify what the mission has of a fence and rally points; the summary fields
    plus ``mismatches`` and ``error`` (lists / None). Rejections and timeouts propagate."""
    fields: dict = dict(NOT_SENT)
    mismatches: list[str] = []
    errors = []
    for report in upload_fence_and_rally(link, mission, timeout_s=max(0.0, timeout_s)):
        fields[f"{report.kind}_items"] = report.items
        fields[f"{report.kind}_verified"] = report.verified
        mismatches += report.mismatches
        if report.error:
            errors.append(report.error)
    fields["ok"] = all(fields[f"{kind}_verified"] is not False for kind in ("fence", "rally"))
    fields["mismatches"] = mismatches
    fields["error"] = "; ".join(errors) or None
    return fields


def sent_text(fields: dict) -> str:
    """One line saying what was done with the fence and rally points (for the human output)."""
    parts = []
    for kind, name in (("fence", "fence"), ("rally", "rally points")):
        count, verified = fields.get(f"{kind}_items"), fields.get(f"{kind}_verified")
        if count is None:
            parts.append(f"no {name} sent (the vehicle's own left as it was)")
        else:
            parts.append(f"{name}: {count} items {'verified' if verified else 'NOT verified'}")
    return "; ".join(parts)


def read_fence_and_rally(link, timeout_s: float) -> tuple[GeoFence | None, tuple[RallyPoint, ...], dict]:
    """The vehicle's fence and rally points, and the summary fields (``fence_items``,
    ``rally_items``, ``warnings``). A vehicle that cannot give them (it refuses, or does not
    answer) gives none, with a warning: the mission is still saved."""
    try:
        fence, rally = download_fence_and_rally(link, timeout_s=max(0.5, timeout_s))
    except (LinkTimeout, ProtocolError) as exc:
        warning = f"the vehicle's fence and rally points could not be read, none saved: {exc}"
        log.warning("%s", warning)
        return None, (), {"fence_items": None, "rally_items": None, "warnings": [warning]}
    count = len(fence_items(fence)) if fence is not None else 0
    return fence, rally, {"fence_items": count, "rally_items": len(rally), "warnings": []}


def warn_dropped(path: str, dropped: list[str]) -> None:
    """Say on stderr what a file format could not carry (the exit code does not change)."""
    if dropped:
        sys.stderr.write(f"carrot-mav: warning: {path} cannot hold {' and '.join(dropped)}: not saved\n")
