"""ProxSuite's portable build: its solutions do not depend on where the process's memory lies.

In the vectorised builds the last bits follow where the solver's arrays lie
(:mod:`ljump.control.proxqp_backend`): the same QPs solved in a fresh solver after other
allocations differ there. Run with the AVX2 build (a subprocess that imports
``proxsuite`` first), this module's identity test failed for 10 of the 40 QPs (three runs).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ljump.control.proxqp_backend import PORTABLE_BUILD, load_proxqp, loaded_build

pytest.importorskip("proxsuite")


def whole_body_like_qps(count: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    """Dense feasible QPs of the whole-body QP's size (39 unknowns, 12 equalities, 60 bounded
    rows), with odd dimensions so that no row is a whole number of AVX vectors."""
    rng = np.random.default_rng(seed)
    n, n_eq, n_in = 39, 12, 60
    qps = []
    for _ in range(count):
        root = rng.standard_normal((n, n))
        H = root @ root.T + 1e-3 * np.eye(n)
        g = rng.standard_normal(n)
        x0 = rng.standard_normal(n)  # a feasible point: the constraints hold there
        A = rng.standard_normal((n_eq, n))
        C = rng.standard_normal((n_in, n))
        qps.append((H, g, A, A @ x0, C, C @ x0 - rng.uniform(0.0, 1.0, n_in), C @ x0 + rng.uniform(0.0, 1.0, n_in)))
    return qps


def solve_all(qps: list[tuple[np.ndarray, ...]]) -> list[np.ndarray]:
    """Each QP in a new dense solver, cold-started as :class:`ljump.control.qp.QpSolver` does."""
    proxqp = load_proxqp()
    solutions = []
    for H, g, A, b, C, l, u in qps:
        qp = proxqp.dense.QP(H.shape[0], A.shape[0], C.shape[0])
        qp.settings.eps_abs = 1e-9
        qp.settings.verbose = False
        qp.init(H, g, A, b, C, l, u)
        qp.solve()
        assert qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
        solutions.append(np.array(qp.results.x))
    return solutions


def test_ljump_loads_the_portable_build() -> None:
    load_proxqp()
    assert loaded_build() == PORTABLE_BUILD


def test_solutions_do_not_depend_on_earlier_allocations() -> None:
    qps = whole_body_like_qps(40)
    first = solve_all(qps)
    padding = [np.empty(1 + 3 * k) for k in range(7)]  # shifts where the solvers' arrays land
    second = solve_all(qps)
    del padding
    assert all(np.array_equal(a, b) for a, b in zip(first, second))


def test_a_process_that_imported_proxsuite_first_keeps_its_build_and_is_warned() -> None:
    code = ("import logging, proxsuite; logging.basicConfig(); "
            "from ljump.control.proxqp_backend import load_proxqp, loaded_build; "
            "load_proxqp(); print(loaded_build())")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().startswith("proxsuite.proxsuite_pywrap")
    if run.stdout.strip() != PORTABLE_BUILD:  # a CPU with AVX2: the vectorised build is kept
        assert "may not repeat bit for bit" in run.stderr
