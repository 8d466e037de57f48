"""JSON text as ground stations write it: parsed strictly, except for ``//`` comments.

PX4's own test plans carry ``// ...`` after a value; QGroundControl's JSON reader does
not accept them, but removing them (outside strings) leaves valid JSON. NaN and
Infinity literals, which Python's ``json`` would accept, are refused.
"""

from __future__ import annotations

import json

from carrot_mav.files.mission_common import fail


def strip_line_comments(text: str) -> str:
    """Remove ``//`` comments outside JSON strings, keeping every line (for line numbers)."""
    lines = text.split("\n")
    for index, line in enumerate(lines):
        if "//" in line:
            lines[index] = _strip_one(line)
    return "\n".join(lines)


def _strip_one(line: str) -> str:
    in_string = escaped = False
    for position, char in enumerate(line):
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif line.startswith("//", position):
            return line[:position]
    return line


class _Constant(ValueError):
    """NaN / Infinity literals, which JSON does not have."""


def _reject_constant(name: str) -> float:
    raise _Constant(name)


def parse_json(text: str, source: str) -> object:
    """Parse JSON text (comments removed), failing with the line of a syntax error."""
    try:
        return json.loads(strip_line_comments(text), parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        fail(f"invalid JSON: {exc.msg} (column {exc.colno})", source, line=exc.lineno)
    except _Constant as exc:
        fail(f"invalid JSON: {exc} is not a JSON value (a .plan writes null for NaN)", source)
    except (ValueError, RecursionError) as exc:
        fail(f"invalid JSON: {type(exc).__name__}: {str(exc)[:80]}", source)
