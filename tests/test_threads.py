"""IPOPT's BLAS (CasADi's own OpenBLAS) is seen by threadpoolctl and run on one thread."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from threadpoolctl import threadpool_info

from ljump.threads import one_thread


def _casadi_blas() -> list[dict]:
    return [pool for pool in threadpool_info() if "casadi-tp-openblas" in pool["filepath"]]


@pytest.fixture(scope="module")
def ipopt_loaded() -> None:
    """A small IPOPT solve, so that CasADi's IPOPT plugin and its OpenBLAS are loaded."""
    x = ca.MX.sym("x", 2)
    solver = ca.nlpsol("tiny", "ipopt", {"x": x, "f": ca.sumsqr(x - 1)},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    assert np.allclose(np.asarray(solver(x0=[0, 0])["x"]).ravel(), 1.0)
    if not list(Path(ca.__file__).parent.glob("libcasadi-tp-openblas*")):
        pytest.skip("this CasADi build does not bundle its own OpenBLAS")
    assert _casadi_blas(), "ljump.threads registers CasADi's OpenBLAS with threadpoolctl"


def test_one_thread_limits_casadi_openblas_and_restores_it(ipopt_loaded: None) -> None:
    before = [pool["num_threads"] for pool in _casadi_blas()]
    with one_thread():
        assert [pool["num_threads"] for pool in _casadi_blas()] == [1] * len(before)
        assert all(pool["num_threads"] == 1 for pool in threadpool_info() if pool["user_api"] == "blas")
    assert [pool["num_threads"] for pool in _casadi_blas()] == before


def test_an_nlp_solve_runs_ipopt_inside_one_thread(ipopt_loaded: None, monkeypatch: pytest.MonkeyPatch) -> None:
    """NlpProblem.solve calls IPOPT inside :func:`one_thread`: CasADi's BLAS on one thread."""
    import ljump.transcription.problem as problem

    seen: list[list[int]] = []
    real = problem.one_thread

    @contextmanager
    def spy() -> Iterator[None]:
        with real():
            seen.append([pool["num_threads"] for pool in _casadi_blas()])
            yield

    monkeypatch.setattr(problem, "one_thread", spy)
    nlp = problem.NlpProblem("quadratic")
    x = nlp.variable("x", 2, lower=-10.0, upper=10.0)
    nlp.objective("distance", ca.sumsqr(x - 3.0))
    assert nlp.solve().success
    assert seen == [[1] * len(_casadi_blas())]
