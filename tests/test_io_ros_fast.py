"""The fast reading of ROS YAML (dynscale.io.ros_yaml) gives what PyYAML gives, or None."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dynscale.io import read_samples
from dynscale.io import ros as ros_module
from dynscale.io.ros_yaml import LIST_FIELDS, fast_messages

yaml = pytest.importorskip("yaml")

numbers = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.integers(-(10**6), 10**6),
)


@st.composite
def messages(draw):
    """A JointTrajectory as a mapping: 1-3 joints, 1-12 points, each list field given for
    every point or empty (as MoveIt writes "not given")."""
    n = draw(st.integers(1, 3))
    count = draw(st.integers(1, 12))
    sizes = {key: draw(st.sampled_from([0, n])) for key in LIST_FIELDS}
    sizes["positions"] = n
    points = [
        {
            **{key: draw(st.lists(numbers, min_size=k, max_size=k)) for key, k in sizes.items()},
            "time_from_start": {
                "sec": draw(st.integers(0, 2**31)),
                "nanosec": draw(st.integers(0, 10**9 - 1)),
            },
        }
        for _ in range(count)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": draw(st.sampled_from(["", "x"]))},
        "joint_names": [f"j{i}" for i in range(n)],
        "points": points,
    }


def _same(fast: dict, slow: dict) -> None:
    assert fast["joint_names"] == slow["joint_names"] and fast["header"] == slow["header"]
    table = fast["points"]
    assert len(table) == len(slow["points"])
    ns = [
        p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"]
        for p in slow["points"]
    ]
    assert table.stamps.tolist() == ns
    for key in LIST_FIELDS:
        want = np.array([p[key] for p in slow["points"]], dtype=float).reshape(len(ns), -1)
        np.testing.assert_array_equal(table.fields[key], want)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(docs=st.lists(messages(), min_size=1, max_size=3))
def test_fast_reading_is_pyyaml_reading(docs):
    """dynscale's export and ros2 topic echo: block lists, each message followed by ---."""
    text = "".join(yaml.safe_dump(d, sort_keys=False) + "---\n" for d in docs)
    fast = fast_messages(text)
    assert fast is not None and len(fast) == len(docs)
    for got, want in zip(fast, yaml.safe_load_all(text), strict=False):
        _same(got, want)


BASE = (
    "joint_names:\n- a\npoints:\n- positions:\n  - 0.5\n  time_from_start:\n"
    "    sec: 1\n    nanosec: 20\n"
)


@pytest.mark.parametrize(
    "text",
    [
        BASE.replace("  - 0.5", "  - 1e5"),  # a string in YAML 1.1 (no sign in the exponent)
        BASE.replace("  - 0.5", "  - 012"),  # octal in YAML 1.1
        BASE.replace("  - 0.5", "  - .inf"),
        BASE.replace("  - 0.5", "  - 0.5 # comment"),
        BASE.replace("- positions:\n  - 0.5", "- positions: [0.5]"),  # a flow list
        BASE.replace("joint_names:\n- a", "joint_names: &n\n- a"),  # an anchor
        BASE.replace("sec: 1", "sec: 1.5"),
        BASE + "- positions:\n  - 0.5\n  - 0.6\n  time_from_start:\n    sec: 1\n    nanosec: 20\n",
        BASE + "extra: 1\n",
        BASE.replace("\n", "\r\n"),
    ],
)
def test_other_layouts_are_left_to_pyyaml(text):
    assert fast_messages(text) is None


def test_a_file_reads_the_same_either_way(tmp_path, monkeypatch):
    """read_samples of an export: the fast reading and PyYAML's give the same samples."""
    import dynscale
    from dynscale.io.export import write_motion

    traj = dynscale.RestToRest([0.3, -0.2], [1.1, 0.6], 1.0)
    motion = dynscale.scale(dynscale.planar_2r(), traj, [90.0, 30.0]).motion(1.0, rate=300.0)
    path = write_motion(motion, tmp_path / "m.yaml")
    fast = read_samples(path)
    monkeypatch.setattr(ros_module, "fast_messages", lambda text: None)
    slow = read_samples(path)
    assert fast.joint_names == slow.joint_names and fast.source == slow.source
    for a, b in zip(
        (fast.times, fast.positions, *fast.rates),
        (slow.times, slow.positions, *slow.rates),
        strict=True,
    ):
        np.testing.assert_array_equal(a, b)
    assert len(fast.rates) == 4
