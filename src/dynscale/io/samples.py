"""Readers of sampled joint positions: CSV, .npy and .npz files.

File conventions (shared with the writers of :mod:`dynscale.io`): a CSV has a time column,
then one column per joint; an .npz holds arrays ``t`` (samples,) and ``q`` (samples, joints);
an .npy is one array (samples, 1 + joints).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .fields import JobFileError, fail

__all__ = ["read_samples"]


def read_samples(path: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, positions) from a CSV, .npy or .npz file."""
    if not path.is_file():
        raise fail(name, "a readable file of samples", f"{str(path)!r}, which does not exist")
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            arr = np.load(path, allow_pickle=False)
            if arr.ndim != 2 or arr.shape[1] < 2:
                raise fail(
                    name,
                    "an array of shape (samples, 1 + joints): time, then joints",
                    f"shape {arr.shape}",
                )
            return arr[:, 0].astype(float), arr[:, 1:].astype(float)
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                keys = set(data.files)
                tkey = next((k for k in ("t", "time", "times") if k in keys), None)
                if tkey is None or "q" not in keys:
                    raise fail(
                        name,
                        "arrays 't' (times) and 'q' (positions) in the .npz",
                        f"arrays {sorted(keys)}",
                    )
                return data[tkey].astype(float), data["q"].astype(float)
        if suffix in (".csv", ".txt"):
            return _read_csv(path, name)
    except JobFileError:
        raise
    except (OSError, ValueError, TypeError) as e:
        raise fail(name, "a readable file of samples", f"{str(path)!r} ({e})") from e
    raise fail(name, "a .csv, .npy or .npz file", f"{str(path)!r}")


def _read_csv(path: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    rows: list[list[float]] = []
    width = None
    with path.open(newline="", encoding="utf-8") as f:
        for lineno, row in enumerate(csv.reader(f), start=1):
            cells = [c.strip() for c in row]
            if not cells or not any(cells) or cells[0].startswith("#"):
                continue
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if not rows and width is None:  # the header line
                    width = len(cells)
                    continue
                raise fail(
                    name, "numbers in every column", f"{row!r} on line {lineno} of {path.name}"
                ) from None
            if width is None:
                width = len(values)
            if len(values) != width:
                raise fail(
                    name,
                    f"{width} columns on every line",
                    f"{len(values)} on line {lineno} of {path.name}",
                )
            rows.append(values)
    if not rows:
        raise fail(name, "samples in the CSV file", f"no data lines in {path.name}")
    arr = np.array(rows)
    if arr.shape[1] < 2:
        raise fail(name, "a time column and one column per joint", "1 column")
    return arr[:, 0], arr[:, 1:]
