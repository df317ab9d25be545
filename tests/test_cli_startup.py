"""Start-up of the command line: what ``import dynscale`` and ``dynscale --help`` load.

No timed assertions: the times are measured by ``benchmarks/bench_cli.py``.
"""

import gc
import io
import subprocess
import sys
from pathlib import Path

import pytest

import dynscale

CASE1 = Path(__file__).resolve().parents[1] / "examples" / "case1.toml"
HEAVY = ("numpy", "pinocchio", "numba", "scipy", "matplotlib", "casadi")


def _loaded(code: str) -> set[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


@pytest.mark.parametrize(
    "code",
    [
        "import dynscale",
        "import dynscale.cli",
        "from dynscale.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
        "from dynscale.cli import main\ntry:\n    main(['scale', '--help'])\nexcept SystemExit:\n"
        "    pass",
    ],
)
def test_help_imports_nothing_heavy(code):
    loaded = _loaded(code)
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}


def test_scale_does_not_import_plotting_optimizer_or_integrator(tmp_path):
    code = (
        "import contextlib, io\nfrom dynscale.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    main(['scale', {str(CASE1)!r}])"
    )
    loaded = _loaded(code)
    for name in ("matplotlib", "casadi", "scipy.integrate", "dynscale.timing.driver"):
        assert name not in loaded, name


# After a run of case1: whether a kernel compiled (a cold cache), how many kernels the
# imported modules define, and the numba dispatchers made for them.
_DISPATCHERS = """
import contextlib, gc, io, sys
from numba.core import event
from numba.core.dispatcher import Dispatcher
from dynscale._numba import Kernel
from dynscale.cli import main
compiled = []
class Seen(event.Listener):
    def on_start(self, ev):
        compiled.append(ev)
    def on_end(self, ev):
        pass
event.register("numba:compile", Seen())
with contextlib.redirect_stdout(io.StringIO()):
    main(["scale", sys.argv[1]])
objects = gc.get_objects()
kernels = [o for o in objects if isinstance(o, Kernel)]
made = [o for o in objects if isinstance(o, Dispatcher)
        and o.py_func.__module__.startswith("dynscale.")]
print(bool(compiled), len(kernels), " ".join(sorted(d.py_func.__name__ for d in made)))
"""


def test_scale_makes_only_the_dispatchers_of_the_kernels_it_calls():
    for _ in range(2):  # a cold cache is filled by the first run
        out = subprocess.run(
            [sys.executable, "-c", _DISPATCHERS, str(CASE1)], capture_output=True, text=True
        )
        assert out.returncode == 0, out.stderr
        compiled, kernels, *made = out.stdout.split()
        if compiled == "False":
            break
    assert compiled == "False"
    assert int(kernels) > 40  # every kernel and helper of the modules the command imported
    # the four that case1 runs (loaded from the cache: the helpers they inline are not made)
    assert made == ["_fill_kernel", "_intersect_groups", "_rnea_kernel", "row_sets"]


def test_lazy_namespace_is_complete():
    assert sorted(dynscale.__all__) == sorted(dynscale._EXPORTS)
    assert set(dynscale.__all__) <= set(dir(dynscale))
    for name in dynscale.__all__:
        value = getattr(dynscale, name)
        assert getattr(value, "__name__", name) == name
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = dynscale.no_such_name


def test_importing_a_module_keeps_the_function_of_the_namespace():
    code = (
        "import dynscale.verification, dynscale.simulation, dynscale\n"
        "print(callable(dynscale.verify), callable(dynscale.simulate))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "True"]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _compiled(module: str, body: str = "x + 1.0"):
    """A new function of ``module``, compiled by numba here (no cache): a real compile."""
    from numba import njit

    space: dict = {"__name__": module}
    exec(f"def f(x):\n    return {body}\n", space)
    njit(cache=False)(space["f"])(1.0)


@pytest.mark.parametrize("terminal", [True, False])
def test_a_compile_of_a_dynscale_kernel_says_one_line_once_on_a_terminal(monkeypatch, terminal):
    from dynscale import _numba

    stderr = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stderr)
    monkeypatch.setattr(_numba._NOTICE, "due", True)  # as in a new process
    _compiled("someone_else")  # a kernel of the user's: not ours to announce
    assert stderr.getvalue() == ""
    _compiled("dynscale.probe")
    _compiled("dynscale.probe", "x * 2.0")  # once per process
    assert stderr.getvalue() == (_numba.COMPILE_NOTICE + "\n" if terminal else "")
    assert not _numba._NOTICE.due


def test_start_up_pauses_the_collector_then_freezes_what_it_made():
    from dynscale.cli.common import start_up

    assert gc.isenabled() and gc.get_freeze_count() == 0
    try:
        with start_up():
            assert not gc.isenabled()
            made = [[] for _ in range(1000)]
        assert gc.isenabled() and gc.get_freeze_count() >= len(made)
    finally:
        gc.unfreeze()
    gc.disable()  # a caller that manages the collector: left alone
    try:
        with start_up():
            pass
        assert not gc.isenabled() and gc.get_freeze_count() == 0
    finally:
        gc.enable()


# Counts the collector's passes by generation over a warm `scale case1` in this process.
_COLLECTIONS = """
import contextlib, gc, io, sys
counts = [0, 0, 0]
gc.callbacks.append(lambda phase, info: phase == "stop" and counts.__setitem__(
    info["generation"], counts[info["generation"]] + 1))
from dynscale.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    main(["scale", *sys.argv[1:]])
print(*counts)
"""


def test_numba_target_is_made_inside_the_paused_start_up():
    """numba's target (some 60,000 objects, made before its first kernel loads) is
    initialised while the collector is paused and frozen with the imports: without it the
    collector ran 121 young and 10 middle passes over a warm ``scale case1``, 13 and 1
    with it."""
    subprocess.run([sys.executable, "-c", _COLLECTIONS, str(CASE1)], check=True)  # warm
    out = subprocess.run(
        [sys.executable, "-c", _COLLECTIONS, str(CASE1)], capture_output=True, text=True
    )
    young, middle, old = (int(x) for x in out.stdout.split())
    assert young < 40 and middle < 4 and old == 0, (young, middle, old)


def test_drawing_pauses_the_collector_and_gives_it_back():
    from dynscale.cli.common import drawing

    assert gc.isenabled()
    with drawing():
        assert not gc.isenabled()
    assert gc.isenabled() and gc.get_freeze_count() == 0
    with pytest.raises(ValueError, match="a figure failed"), drawing():  # given back too
        raise ValueError("a figure failed")
    assert gc.isenabled()
    gc.disable()  # a caller that manages the collector: left alone
    try:
        with drawing():
            assert not gc.isenabled()
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_figures_are_drawn_with_the_collector_paused(tmp_path):
    """The figures of ``scale case1 --plots`` (matplotlib's import and six figures) run no
    pass of the collector: with it on they ran about 150 young, 13 middle and 1 full pass
    over a Panda job (0.09-0.10 s of CPU)."""
    argv = [sys.executable, "-c", _COLLECTIONS, str(CASE1)]
    subprocess.run(argv, check=True, capture_output=True)  # warm
    plain = subprocess.run(argv, capture_output=True, text=True, check=True)
    plots = [*argv, "--plots", str(tmp_path / "plots")]
    drawn = subprocess.run(plots, capture_output=True, text=True, check=True)
    assert len(list((tmp_path / "plots").glob("*.png"))) >= 4
    before = [int(x) for x in plain.stdout.split()]
    after = [int(x) for x in drawn.stdout.split()]
    # the same passes as without figures, give or take the rows kept for them
    assert after[0] <= before[0] + 10 and after[1] <= before[1] + 1 and after[2] == 0, (
        before,
        after,
    )


def test_main_gives_the_collector_back_as_it_was(capsys):
    from dynscale.cli import main

    assert main(["scale", str(CASE1), "--samples", "11"]) == 0
    assert "case1" in capsys.readouterr().out
    assert gc.isenabled() and gc.get_freeze_count() == 0


def _twice(x):
    return 2.0 * x


def test_the_kernel_decorator_is_used_as_numba_njit_is():
    from dynscale._numba import njit

    bare = njit(_twice)  # cached next to this file
    typed = njit("float64(float64)", cache=False)(_twice)  # compiled at decoration
    assert bare(1.5) == typed(1.5) == 3.0
    assert len(typed.signatures) == 1 and bare.stats.cache_path  # an on-disk cache


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('model = "planar_2r"', 'model = "planar2r"'), "robot.model: expected one of"),
        (("[limits]", "[limit]"), "limit: unknown field (did you mean 'limits'?)"),
        (('type = "rest_to_rest"', 'type = "rest2rest"'), "trajectory.type: expected one of"),
        (("duration = 1.0", "durations = 1.0"), "trajectory.durations: unknown field"),
        (("gravity = false", "gravity = "), "expected valid TOML"),
    ],
)
def test_job_file_error_before_any_numerical_import(tmp_path, edit, message):
    """A mistyped job file is reported (exit 2, one line) from its structure alone: numpy,
    Pinocchio and numba never load (``make bench`` times it)."""
    job = tmp_path / "bad.toml"
    job.write_text(CASE1.read_text(encoding="utf-8").replace(*edit), encoding="utf-8")
    code = (
        "import contextlib, io, sys\nfrom dynscale.cli import main\nerr = io.StringIO()\n"
        f"with contextlib.redirect_stderr(err):\n    status = main(['scale', {str(job)!r}])\n"
        "print(status)\nprint(err.getvalue().strip())"
    )
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nprint(' '.join(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    assert out[0] == "2" and out[1].startswith(f"dynscale: error: {job}: ") and message in out[1]
    assert not {m for m in out[2].split() if m.split(".")[0] in HEAVY}
