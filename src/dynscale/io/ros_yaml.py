"""A fast reading of JointTrajectory YAML as ``ros2 topic echo`` and dynscale's export print it.

PyYAML builds every number of a message as a Python object through its pure-Python resolver
and constructor: about 10 µs a number, 0.3 ms a point of 7 joints. The points of such a file
all have one layout (the same keys, the same number of values, one per line), so
:func:`fast_messages` reads the layout once from the first point, checks that every point has
it line by line, and converts each column of numbers at once. Anything else (flow lists of
numbers, anchors, tags, quoted or other scalars than plain decimals, keys after ``points``)
gives None, and the caller reads the file with PyYAML, which gives the same values (a test
compares them) and its own messages for what is wrong.

Examples
--------
>>> text = '''joint_names:
... - a
... points:
... - positions:
...   - 0.5
...   velocities: []
...   time_from_start:
...     sec: 1
...     nanosec: 20
... '''
>>> (doc,) = fast_messages(text)
>>> doc["joint_names"], doc["points"].stamps.tolist(), doc["points"].fields["positions"].tolist()
(['a'], [1000000020], [[0.5]])
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["PointTable", "fast_messages"]

#: The fields of a JointTrajectoryPoint read as lists of numbers.
LIST_FIELDS = ("positions", "velocities", "accelerations", "effort")
# YAML 1.1's plain decimals as PyYAML resolves them: a float has a dot (and a signed
# exponent), an int no leading zero (012 is octal there); anything else is left to PyYAML
_FLOAT = r"[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+][0-9]+)?"
_INT = r"[-+]?(?:0|[1-9][0-9]*)"
_NUMBER = rf"(?:{_FLOAT}|{_INT})"
_ITEM = re.compile(r"( *- )(\S+)")  # a number of a block list
_PART = re.compile(r"(    (?:sec|nanosec): )(\S+)")  # a part of time_from_start
_KEY = re.compile(r"(?:- |  )([a-z_]+):( \[\])?")  # a field of the point
_DOCUMENT = re.compile(r"^(?:---|\.\.\.)[ \t]*$", re.M)


@dataclass(frozen=True, eq=False)
class PointTable:
    """The points of a message as arrays, in place of a list of point mappings.

    Attributes
    ----------
    stamps : ndarray of int, shape (P,)
        ``time_from_start`` of each point, ns.
    fields : dict of str to ndarray, shape (P, k)
        Each list field the points have, k values a point (0 for an empty list).
    """

    stamps: np.ndarray
    fields: dict[str, np.ndarray]

    def __len__(self) -> int:
        return int(self.stamps.size)


def fast_messages(text: str) -> list[dict[str, Any]] | None:
    """The documents of a YAML text of JointTrajectory messages, each a mapping whose
    ``points`` is a :class:`PointTable`; None when the text is not of the one layout read
    here (PyYAML then reads it)."""
    if "&" in text or "*" in text or "!" in text or "\t" in text:  # anchors, aliases, tags
        return None
    docs = []
    # documents end with a line "---": split there (any other marker: PyYAML's reading)
    parts = ("\n" + text).split("\n---\n")
    if any(_DOCUMENT.search(part) for part in parts):
        return None
    for part in parts:
        if not part.strip(" \n"):
            continue
        doc = _message(part)
        if doc is None:
            return None
        docs.append(doc)
    return docs or None


def _message(text: str) -> dict[str, Any] | None:
    """One document: the lines before ``points:`` by PyYAML (a few), the points here."""
    import yaml

    head, sep, body = ("\n" + text.lstrip("\n")).partition("\npoints:\n")
    if not sep or not body.startswith("- "):
        return None
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        doc = yaml.load(head, Loader=loader)
    except yaml.YAMLError:
        return None
    if not isinstance(doc, dict) or "points" in doc:
        return None
    table = _points(body.rstrip("\n").split("\n"))
    if table is None:
        return None
    doc["points"] = table
    return doc


def _points(lines: list[str]) -> PointTable | None:
    """The points of the lines after ``points:``, all in the first point's layout."""
    # the lines of the first point: up to the next line that starts a point
    size = next((i for i, line in enumerate(lines[1:100_000], 1) if line[:2] == "- "), len(lines))
    count, rest = divmod(len(lines), size)
    if rest:
        return None
    layout = _layout(lines[:size])
    if layout is None:
        return None
    keys, columns, parts = layout
    # every point has the first one's key lines (its first line starts it), and its number
    # lines' prefixes: every line is checked
    for k, line in keys.items():
        if lines[k::size] != [line] * count:
            return None
    fields: dict[str, list[np.ndarray]] = {}
    for name, rows in columns.items():
        fields[name] = []
        for k, prefix in rows:
            values = _column(lines[k::size], prefix, _NUMBER)
            if values is None:
                return None
            fields[name].append(values)
    sec, nanosec = (_column(lines[k::size], p, _INT) for k, p in parts)
    if sec is None or nanosec is None or np.abs(sec).max() > 9e9 or np.abs(nanosec).max() > 9e9:
        return None  # beyond an int64 of nanoseconds: PyYAML's integers, checked there
    sec, nanosec = sec.astype(np.int64), nanosec.astype(np.int64)
    arrays = {
        name: np.column_stack(cols) if cols else np.empty((count, 0))
        for name, cols in fields.items()
    }
    return PointTable(sec * 10**9 + nanosec, arrays)


Layout = tuple[dict[int, str], dict[str, list[tuple[int, str]]], list[tuple[int, str]]]


def _layout(point: list[str]) -> Layout | None:
    """A point's key lines (index → line), the number lines of each list field (index and
    prefix) and those of time_from_start's sec and nanosec; None for any other layout."""
    keys: dict[int, str] = {}
    columns: dict[str, list[tuple[int, str]]] = {}
    parts: dict[str, tuple[int, str]] = {}
    field = None
    for i, line in enumerate(point):
        key = _KEY.fullmatch(line)
        item = _ITEM.fullmatch(line)
        part = _PART.fullmatch(line)
        if key and (i == 0) == line.startswith("- "):
            field = key.group(1)
            known = (*LIST_FIELDS, "time_from_start")
            empty = key.group(2) is not None
            if field in columns or field in parts or field not in known:
                return None
            if (field == "time_from_start") == (empty or field in LIST_FIELDS):
                return None
            keys[i] = line
            if field != "time_from_start":
                columns[field] = []
        elif item and item.group(1) == "  - " and field in columns:
            columns[field].append((i, item.group(1)))
        elif part and field == "time_from_start":
            name = part.group(1).strip().rstrip(":")
            if name in parts:
                return None
            parts[name] = (i, part.group(1))
        else:
            return None
        if i > 0 and line.startswith("- "):
            return None
    if set(parts) != {"sec", "nanosec"}:
        return None
    return keys, columns, [parts["sec"], parts["nanosec"]]


def _column(lines: list[str], prefix: str, number: str) -> np.ndarray | None:
    """The numbers after ``prefix`` on each line, if every line is the prefix and one plain
    decimal (the regular expression ``number``), else None; an int column stays exact."""
    text = "\n".join(lines) + "\n"
    if re.fullmatch(rf"(?:{re.escape(prefix)}{number}\n)*", text) is None:
        return None
    values = text.split()[1::2]  # "- 0.5" or "sec: 3": the number is every second word
    if number == _INT:
        return np.array([int(v) for v in values], dtype=object)
    return np.array(values, dtype=float)
