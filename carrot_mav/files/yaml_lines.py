"""Reading YAML mission text safely, with lines: the loader behind carrot_mav.files.yaml_format.

``LineLoader`` is a safe loader (libyaml's parser when present) that refuses aliases (a
mission does not need them, and they allow "billion laughs" files) and duplicate keys, and
builds every mapping as a ``LineMap`` that remembers the line it starts on and the line of
each key; ``line_of`` reads them back for error messages. ``parse_yaml`` turns a YAML error
into a MissionFileError naming the file and line.

This module owns the YAML parsing; what the keys mean is carrot_mav.files.yaml_format.
"""

from __future__ import annotations

import yaml

from carrot_mav.files.mission_common import fail


class LineMap(dict):
    """A mapping that remembers the line it starts on (``line``) and the line of each key
    (``key_lines``)."""

    __slots__ = ("key_lines", "line")
    key_lines: dict[object, int]
    line: int


def line_of(mapping: object, key: object = None) -> int | None:
    """The line of ``key`` in a loaded mapping, else of the mapping itself."""
    key_lines = getattr(mapping, "key_lines", {})
    if key is not None and key in key_lines:
        return key_lines[key]
    return getattr(mapping, "line", None)


class LineLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """Safe YAML loader (libyaml's parser when present): no aliases, no duplicate keys,
    mappings carry their lines."""

    def construct_object(self, node, deep=False):
        # An alias is the same node met a second time.
        if node in self.constructed_objects or node in self.recursive_objects:
            raise yaml.constructor.ConstructorError(
                None, None, "aliases (*name) are not allowed; this anchored value is used again",
                node.start_mark)
        return super().construct_object(node, deep)


def _construct_map(loader: LineLoader, node: yaml.MappingNode) -> LineMap:
    loader.flatten_mapping(node)
    data = LineMap()
    data.line, data.key_lines = node.start_mark.line + 1, {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in data
        except TypeError:
            raise yaml.constructor.ConstructorError(None, None, "a key must be a plain value",
                                                    key_node.start_mark) from None
        if duplicate:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        data[key] = loader.construct_object(value_node, deep=True)
        data.key_lines[key] = key_node.start_mark.line + 1
    return data


LineLoader.add_constructor("tag:yaml.org,2002:map", _construct_map)


def parse_yaml(text: str, source: str) -> object:
    """The plain data of ``text`` (``LineLoader``: mappings carry their lines); a syntax or other
    YAML error is a MissionFileError naming ``source`` (and the line where known)."""
    try:
        return yaml.load(text, Loader=LineLoader)  # a safe loader: plain data only
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        fail(f"YAML syntax error: {exc.problem or exc.context}", source, line=mark.line + 1 if mark else None)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError) as exc:
        fail(f"YAML error: {type(exc).__name__}: {str(exc)[:100]}", source)
