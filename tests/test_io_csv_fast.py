"""CSV files read by numpy's parser (the fast path) mean what the line-by-line reading means:
the same numbers, the same refusals with the line that is wrong."""

import csv
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynscale.io import JobFileError, read_samples

NAMES = ["t", "joint1", "dq:joint1", "joint2"]


def _by_csv_module(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The independent oracle: every line that is not blank, a comment or the header, and
    the times since the first, from their decimal text."""
    rows, stamps = [], []
    with path.open(newline="", encoding="utf-8") as f:
        for row in csv.reader(f):
            cells = [c.strip() for c in row]
            if not any(cells) or cells[0].startswith("#") or cells[0] == "t":
                continue
            rows.append([float(c) for c in cells])
            stamps.append(Decimal(cells[0]))
    return np.array(rows), np.array([float(x - stamps[0]) for x in stamps])


def _no_slow_path(*args, **kwargs):
    raise AssertionError("a plain CSV file was read line by line")


finite = st.floats(-1e6, 1e6, allow_nan=False)
extra = st.sampled_from(["", "# a comment", "   ", ",,,", "  # indented, comment"])


@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(st.lists(finite, min_size=4, max_size=4), min_size=1, max_size=30),
    noise=st.lists(st.tuples(st.integers(0, 30), extra), max_size=5),
    header=st.booleans(),
    spaces=st.booleans(),
)
def test_plain_csv_gives_the_rows_of_the_csv_module(
    tmp_path_factory, values, noise, header, spaces
):
    sep = ", " if spaces else ","
    values.sort(key=lambda row: row[0])  # times never decrease (else refused: tested below)
    lines = [sep.join(repr(x) for x in row) for row in values]
    for at, text in sorted(noise, reverse=True):
        lines.insert(min(at, len(lines)), text)
    if header:
        lines.insert(0, sep.join(NAMES))
    path = tmp_path_factory.mktemp("csv") / "s.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.MonkeyPatch.context() as patch:  # a plain file never takes the slow path
        patch.setattr(csv, "reader", _no_slow_path)
        got = read_samples(path)
    want, since_first = _by_csv_module(path)
    np.testing.assert_array_equal(got.times, since_first)
    if header:
        assert got.joint_names == ("joint1", "joint2")
        np.testing.assert_array_equal(got.positions, want[:, [1, 3]])
    else:
        assert got.joint_names is None
        np.testing.assert_array_equal(got.positions, want[:, 1:])


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("t,joint1\n0,1\n1,x\n", r"expected numbers in every column, got \['1', 'x'\] on line 3"),
        ("t,joint1\n0,1\n1,2,3\n", "expected 2 columns on every line, got 3 on line 3"),
        ("t,joint1\n0,1 # late comment\n", "expected numbers in every column"),
        ("t,joint1\n", "expected samples in the CSV file, got no data lines"),
        ('t,joint1\n0,"1"\n1,2\n', None),  # quoted numbers: the csv module reads them
    ],
)
def test_what_numpy_cannot_parse_is_read_line_by_line(tmp_path, body, message):
    path = tmp_path / "s.csv"
    path.write_text(body)
    if message is None:
        np.testing.assert_array_equal(read_samples(path).positions, [[1.0], [2.0]])
        return
    with pytest.raises(JobFileError, match=message):
        read_samples(path)
