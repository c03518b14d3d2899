"""The dotted keys of a sweep file (``motion.speed``, ``track.overrides.k_pad``,
``vehicles[0].position``): parsed, applied to a base scenario's tables, and named as the
Dataset's dimensions; and the error every part of a sweep raises."""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping


class SweepError(ValueError):
    """A sweep file is invalid; the message names the file, the key, the value and what is
    allowed."""


#: Scenario tables a sweep key may start with.
_KEY_TABLES = {"track", "vehicles", "motion", "irregularity", "spectrum", "output"}


_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def parse_key(key: object, where: str) -> tuple[str | int, ...]:
    """``"vehicles[0].overrides.k1"`` -> ``("vehicles", 0, "overrides", "k1")``."""
    if not isinstance(key, str) or not key:
        raise SweepError(f"{where}: key = {key!r} must be a dotted scenario key such as "
                         "\"track.overrides.k_pad\"")
    path: list[str | int] = []
    for seg in key.split("."):
        m = _SEGMENT.match(seg)
        if not m:
            raise SweepError(f"{where}: key = {key!r}: {seg!r} is not a name or name[index]")
        path.append(m.group(1))
        if m.group(2) is not None:
            path.append(int(m.group(2)))
    if path[0] not in _KEY_TABLES:
        raise SweepError(f"{where}: key = {key!r} must start with one of "
                         f"{', '.join(sorted(_KEY_TABLES))}")
    if (path[0] == "vehicles") != (len(path) > 1 and isinstance(path[1], int)):
        raise SweepError(f"{where}: key = {key!r}: vehicles are addressed as "
                         "vehicles[i].key (i from 0, front to back); other tables have no index")
    if len(path) < 2 + (path[0] == "vehicles"):
        raise SweepError(f"{where}: key = {key!r} names a table, not a value")
    return tuple(path)


def assign(data: dict, path: tuple[str | int, ...], value: object, where: str) -> None:
    """Set ``value`` at ``path`` in the scenario tables ``data`` (in place)."""
    node = data
    for i, seg in enumerate(path[:-1]):
        if isinstance(seg, int):
            if not isinstance(node, list) or seg >= len(node):
                n = len(node) if isinstance(node, list) else 0
                raise SweepError(f"{where}: vehicles[{seg}] does not exist: the base scenario "
                                 f"has {n} vehicle(s)")
            node = node[seg]
            continue
        nxt = path[i + 1]
        if seg not in node:
            node[seg] = [] if isinstance(nxt, int) else {}
        node = node[seg]
        if not isinstance(node, dict | list):
            raise SweepError(f"{where}: {'.'.join(map(str, path[:i + 1]))} is a value, not a "
                             "table")
    last = path[-1]
    if path[:-1] == ("motion",) and last in ("speed", "speeds"):
        node.pop("speeds" if last == "speed" else "speed", None)
    node[last] = value


def dimension_name(key: str) -> str:
    """A dimension or variable name for a key: ``vehicles[0].overrides.k1`` ->
    ``vehicles_0_overrides_k1``."""
    return re.sub(r"[^A-Za-z0-9_]+", "_", key).strip("_")


def apply(base: Mapping, values: Mapping[str, object], where: str) -> dict:
    """A deep copy of the scenario tables ``base`` with ``values`` set by dotted key."""
    data = copy.deepcopy(dict(base))
    for key, value in values.items():
        assign(data, parse_key(key, where), value, f"{where}: {key}")
    return data


def flatten(data, prefix=()):
    if isinstance(data, Mapping):
        for k, v in data.items():
            yield from flatten(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from flatten(v, prefix + (i,))
    else:
        yield (prefix, repr(data))
