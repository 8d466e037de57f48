"""Reading one of the vehicle's parameters by name: PARAM_REQUEST_READ, answered by
PARAM_VALUE (mavlink.io "Parameter Protocol"), asked again on silence, bounded.

A plain function of a port (``carrot_mav.mavlink.port``). The value is checked as any
number from outside: NaN, infinity or beyond float32 is no value (None, and logged).
"""

from __future__ import annotations

import logging
import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.mavlink.port import MessagePort, target_of, wait_for

log = logging.getLogger("carrot_mav.mavlink.link")

FLOAT32_MAX = 3.4028234663852886e38
"""The largest finite float32: PARAM_VALUE carries its value as one."""


def _param_id(msg) -> str:
    raw = msg.param_id
    text = raw.decode("ascii", "replace") if isinstance(raw, bytes) else str(raw)
    return text.split("\x00", 1)[0]


def read_param(port: MessagePort, name: str, *, timeout_s: float = 3.0, tries: int = 3) -> float | None:
    """The vehicle's parameter ``name`` (at most 16 characters), or None when it does not
    answer within ``timeout_s`` (asked ``tries`` times, evenly spread) or answers no number."""
    if not 0 < len(name) <= 16:
        raise ValueError(f"a parameter name has 1 to 16 characters, got {name!r}")
    target = target_of(port)
    deadline = port.now() + max(0.0, timeout_s)
    wait_s = max(0.05, timeout_s / max(1, tries))
    for _ in range(max(1, tries)):
        port.send(mavlink2.MAVLink_param_request_read_message(target.system, target.component,
                                                              name.encode("ascii"), -1))
        answer = wait_for(port, lambda m: m.get_type() == "PARAM_VALUE" and _param_id(m) == name,
                          min(wait_s, max(0.0, deadline - port.now())))
        if answer is not None:
            value = float(answer.param_value)
            if math.isfinite(value) and abs(value) <= FLOAT32_MAX:
                return value
            log.warning("parameter %s: the vehicle gave %r, not a number", name, value)
            return None
        if port.now() >= deadline:
            break
    log.warning("parameter %s: no answer within %.1f s", name, timeout_s)
    return None
