"""IPOPT's linear solver runs on one BLAS thread, the library's copy MUMPS loaded."""

import sys
from contextlib import contextmanager
from pathlib import Path

import pytest

from dynscale.paper import paper_case
from dynscale.timing import blas, nlp, optimize_timing

casadi = pytest.importorskip("casadi")
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/maps")


def _loaded_copies() -> set[str]:
    """The files of CasADi's OpenBLAS mapped into this process."""
    maps = Path("/proc/self/maps").read_text().splitlines()
    return {line.split()[-1] for line in maps if "libcasadi-tp-openblas" in line}


def _solve_tiny() -> None:
    x = casadi.MX.sym("x")
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
    casadi.nlpsol("tiny", "ipopt", {"x": x, "f": (x - 2) ** 2}, opts)(x0=0)


@linux
def test_the_copy_found_is_the_one_mumps_loaded_and_no_second_one():
    _solve_tiny()
    lib = blas.casadi_openblas()
    assert lib is not None
    assert len(_loaded_copies()) == 1  # a lookup by path would have mapped a second copy
    before = lib.openblas_get_num_threads()
    with blas.one_blas_thread():
        assert lib.openblas_get_num_threads() == 1
    assert lib.openblas_get_num_threads() == before


@linux
def test_every_timing_solve_runs_inside_one_blas_thread(monkeypatch):
    seen: list[int] = []

    @contextmanager
    def spy():
        with blas.one_blas_thread():
            lib = blas.casadi_openblas()
            seen.append(-1 if lib is None else int(lib.openblas_get_num_threads()))
            yield

    monkeypatch.setattr(nlp, "one_blas_thread", spy)
    case = paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, model="rigid", levels=1, simulate=False
    )
    assert res.success and len(seen) >= res.levels[0].exchanges > 0
    assert set(seen) == {1}
    assert len(_loaded_copies()) == 1


@linux
def test_nested_and_concurrent_blocks_restore_the_count_once_the_last_ends():
    import threading

    _solve_tiny()
    lib = blas.casadi_openblas()
    assert lib is not None
    before = lib.openblas_get_num_threads()
    inside, release = threading.Barrier(3), threading.Event()

    def solve():
        with blas.one_blas_thread():
            inside.wait()
            release.wait()

    threads = [threading.Thread(target=solve) for _ in range(2)]
    for t in threads:
        t.start()
    inside.wait()  # both blocks entered
    assert lib.openblas_get_num_threads() == 1
    release.set()
    for t in threads:
        t.join()
    assert lib.openblas_get_num_threads() == before
