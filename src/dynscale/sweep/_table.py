"""The results table: one row per task and model, as a Parquet dataset written in parts."""

from __future__ import annotations

import json
import time
import uuid
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .._files import atomic_path, write_atomic
from ..jobs.sweepfile import Sweep, SweepError

__all__ = [
    "COLUMNS",
    "ResultWriter",
    "failed_tasks",
    "read_table",
    "rows_table",
    "schema",
]

#: Result columns after the task's parameters: name, Arrow type.
COLUMNS: tuple[tuple[str, pa.DataType], ...] = (
    ("status", pa.string()),  # "ok", "empty" (no feasible scaling) or "error"
    ("message", pa.string()),
    ("lambda_max", pa.float64()),
    ("lambda_min", pa.float64()),
    ("fastest_time", pa.float64()),
    ("slowest_time", pa.float64()),
    ("max_kind", pa.string()),  # what sets λ_max: limit kind, joint name, original time
    ("max_joint", pa.string()),
    ("max_time", pa.float64()),
    ("min_kind", pa.string()),
    ("min_joint", pa.string()),
    ("min_time", pa.float64()),
    ("certified", pa.bool_()),
    ("optimized_time", pa.float64()),
    ("optimized_certified", pa.bool_()),
    ("run_time", pa.float64()),
)
_PARAM_TYPES = {
    "float": pa.float64(),
    "floats": pa.list_(pa.float64()),
    "int": pa.int64(),
    "str": pa.string(),
    "bool": pa.bool_(),
}
#: The record of which sweep a folder holds (see :mod:`._folder`).
META = "_sweep.json"
#: The names of the parts of the results (hidden temporary files do not match).
PARTS = "part-*.parquet"


def schema(sweep: Sweep) -> pa.Schema:
    """Columns of a sweep's table: index, task, model, each varied field (and its factor)."""
    cols: list[tuple[str, pa.DataType]] = [
        ("index", pa.int64()),
        ("task", pa.string()),
        ("model", pa.string()),
    ]
    for axis in sweep.axes:
        cols.append((axis.field, _PARAM_TYPES[axis.kind]))
        if axis.factors is not None or axis.base is not None:
            cols.append((f"{axis.field}:factor", pa.float64()))
    return pa.schema(cols + list(COLUMNS))


def rows_table(sweep: Sweep, rows: list[dict[str, Any]]) -> pa.Table:
    """Rows (dicts) as a Table of the sweep's schema."""
    return pa.Table.from_pylist(rows, schema=schema(sweep))


def failed_tasks(table: pa.Table) -> int:
    """Number of tasks with a row of status "error"."""
    status = table.column("status").to_pylist()
    return len(
        {t for t, s in zip(table.column("task").to_pylist(), status, strict=True) if s == "error"}
    )


def _meta(sweep: Sweep) -> dict:
    return {
        "name": sweep.name,
        "digest": sweep.digest,
        "tasks": sweep.size,
        "fields": list(sweep.fields),
    }


class ResultWriter:
    """Write rows to ``out/part-*.parquet`` as they arrive, flushing every few seconds.

    Each part is written to a hidden temporary file and renamed, so a reader (or a resumed
    run) never sees half a part. ``out/_sweep.json`` records which sweep the folder holds;
    the folder is checked first (:func:`._folder.kept_tasks`).

    Raises
    ------
    OutputError
        When the record or a part cannot be written (the message names the file).
    """

    def __init__(
        self,
        out: Path,
        sweep: Sweep,
        *,
        flush_rows: int = 20_000,
        flush_seconds: float = 2.0,
    ):
        self.out = Path(out)
        self.schema = schema(sweep)
        self.flush_rows = flush_rows
        self.flush_seconds = flush_seconds
        self._tables: list[pa.Table] = []
        self._rows = 0
        self._last = time.monotonic()
        self.parts = 0
        write_atomic(self.out / META, json.dumps(_meta(sweep), indent=2) + "\n")

    def add(self, table: pa.Table) -> None:
        """Add the rows of a batch (a Table of the sweep's schema)."""
        self._tables.append(table)
        self._rows += table.num_rows
        late = time.monotonic() - self._last >= self.flush_seconds
        if late or self._rows >= self.flush_rows:
            self.flush()

    def flush(self) -> None:
        """Write the rows added since the last part as a part of their own.

        Interrupted (Ctrl-C, then the run's own last flush), the rows are written once: the
        buffer is emptied before the part is renamed into place, and given back only when
        the part is not there (the rename is atomic); emptied after it, as before, an
        interrupt between the rename and the emptying wrote them twice."""
        self._last = time.monotonic()
        tables = self._tables
        if not tables:
            return
        path = self.out / f"part-{uuid.uuid4().hex}.parquet"
        try:
            self._tables, self._rows = [], 0
            with atomic_path(path) as tmp:
                pq.write_table(pa.concat_tables(tables), tmp)
        except BaseException:
            if not path.exists() and self._tables is not tables:  # not written: keep them
                self._tables = tables + self._tables
                self._rows = sum(t.num_rows for t in self._tables)
            raise
        self.parts += 1


def read_table(out: str | Path) -> Any:
    """The results in ``out`` as a pandas DataFrame, in task order (then model).

    Only the parts are read: other files in the folder (a CSV or figures written there,
    the sweep file itself with ``--out .``) are not results.

    Raises
    ------
    SweepError
        For a folder without parts, or a part that is not a Parquet part of the results
        (the message names it).
    """
    out = Path(out)
    parts = sorted(p for p in out.glob(PARTS) if p.is_file()) if out.is_dir() else []
    if not parts:
        raise SweepError(f"results: expected a folder of sweep results, got {out}", field="out")
    try:
        table = pa.concat_tables([_read_part(part) for part in parts])
    except pa.ArrowInvalid as e:  # parts of two sweeps
        raise SweepError(
            f"{out}: expected the parts of one sweep, got parts with other columns ({e})",
            field="out",
        ) from e
    df = table.to_pandas()
    return df.sort_values(["index", "model"], kind="stable").reset_index(drop=True)


def _read_part(part: Path) -> pa.Table:
    try:
        return pq.read_table(part)
    except (pa.ArrowException, OSError) as e:
        raise SweepError(
            f"{part}: expected a Parquet part of sweep results, got {e}", field="out"
        ) from e
