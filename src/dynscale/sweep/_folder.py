"""The output folder of a sweep: one client at a time, and what a resume may keep.

``out/_sweep.lock`` is held (``fcntl.flock``) by the client writing the folder and holds its
pid; the kernel lets go of it when that process ends, however it ends, so the lock of a
dead client is simply taken over. ``out/_sweep.json`` names the sweep whose results the
folder holds (its digest covers the base job, the settings, the axes and every value).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .._files import make_parent
from ..jobs.sweepfile import Sweep, SweepError
from ..jobs.tasks import task_id
from ._table import PARTS, schema

__all__ = ["LOCK", "META", "PARTS", "kept_tasks", "locked"]

META = "_sweep.json"
LOCK = "_sweep.lock"


def _refuse(path: Path, message: str) -> SweepError:
    return SweepError(f"{path}: {message}", field="out")


def _holder(fd: int) -> str:
    """The pid written in a lock file (or "unknown")."""
    try:
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
    except OSError:
        text = ""
    return text if text.isdigit() else "unknown"


@contextlib.contextmanager
def locked(out: Path) -> Iterator[None]:
    """Hold the folder's lock while the block runs (the folder is made if missing).

    Raises
    ------
    SweepError
        When another live process holds it; the message gives that process's pid.
    OutputError
        When the folder cannot be made or the lock file not written.
    """
    made = not out.exists()
    path = out / LOCK
    make_parent(path)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    held = False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise _refuse(
                out,
                f"expected a folder no other sweep is writing, got one in use by pid "
                f"{_holder(fd)} (wait for it to end, or choose another folder)",
            ) from None
        held = True
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        # only the holder may remove: a client refused here may have seen the folder
        # missing just before the holder made it, and would delete the holder's lock
        if held and made and [p.name for p in out.iterdir()] == [LOCK]:  # nothing written
            path.unlink()
            out.rmdir()
        os.close(fd)  # lets go of the lock


def _meta(out: Path) -> dict[str, Any]:
    meta = out / META
    if not meta.is_file():
        raise _refuse(
            meta,
            "expected the record of the sweep whose results the folder holds, got no such "
            "file (not a folder of dynscale sweep results, or its record was deleted)",
        )
    try:
        data = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise _refuse(
            meta, f"expected a sweep's record (JSON), got an unreadable file ({e})"
        ) from e
    if not isinstance(data, dict) or not isinstance(data.get("digest"), str):
        raise _refuse(meta, f"expected a sweep's record with its digest, got {data!r:.80}")
    return data


def _part_tasks(part: Path, sweep: Sweep) -> set[str]:
    """Ids of the tasks in one part, each checked to be a task of ``sweep``."""
    try:
        got = pq.read_schema(part)
        if not got.remove_metadata().equals(schema(sweep)):
            raise _refuse(
                part,
                "expected the columns of this sweep's results, got other columns (a part "
                "of another sweep: move it away or choose another folder)",
            )
        table = pq.read_table(part, columns=["index", "task", *sweep.fields])
    except (pa.ArrowException, OSError) as e:
        raise _refuse(part, f"expected a Parquet part of sweep results, got {e}") from e
    columns = {name: table.column(name).to_pylist() for name in table.column_names}
    ids: set[str] = set()
    for k, (index, task) in enumerate(zip(columns["index"], columns["task"], strict=True)):
        if task in ids:
            continue
        params = {f: columns[f][k] for f in sweep.fields}
        if not (isinstance(index, int) and 0 <= index < sweep.size) or task != task_id(
            sweep, index, params
        ):
            raise _refuse(
                part,
                f"expected rows of this sweep, got a row (index {index}, task {task}) of "
                "another sweep or another version of it (move the part away or choose "
                "another folder)",
            )
        ids.add(task)
    return ids


def kept_tasks(out: Path, sweep: Sweep, *, resume: bool) -> set[str]:
    """Ids of the tasks whose rows ``out`` holds, for a resume to keep.

    Without ``resume`` a folder holding results is refused; with it, a folder holding
    another sweep's results (or another version of this one: other axes, values, base job
    or settings), a part whose rows are not this sweep's, an unreadable part or record, or
    results without their record, each with the file named.
    """
    parts = sorted(out.glob(PARTS)) if out.is_dir() else []
    if parts and not resume:
        raise SweepError(
            f"out: expected an empty or new folder, got {out} holding results; "
            "resume the run to complete them, or choose another folder",
            field="out",
        )
    if not parts:  # nothing kept (a record without parts is written anew)
        return set()
    old = _meta(out)
    if old["digest"] != sweep.digest:
        raise _refuse(
            out / META,
            f"expected the results of this sweep, got those of {old.get('name')!r} "
            "(another sweep, or this sweep file changed: other axes, values, base job or "
            "settings); choose another folder",
        )
    done: set[str] = set()
    for part in parts:
        done |= _part_tasks(part, sweep)
    return done
