"""Simulations run the numerical libraries' thread pools (BLAS, OpenMP) on one thread.

A multi-threaded BLAS splits a product over its threads and adds the parts in an order that
changes from run to run. A running humanoid is chaotic: it amplifies those last bits into a
different run. In issue 8's batches, seed 1's jittered jump gave spans of 2.31205 and
2.31248 m (ankle-stop peaks 1057 and 676 N m) in two fresh processes on two BLAS threads, and
the same bits on one. The controller's matrices are small (27 velocities), and the limit cost
nothing measurable: the done-when jump's tick median was 1.78 ms with it, 1.77 ms without. Pure
Python over :mod:`threadpoolctl`, which limits the libraries already loaded, where an
environment variable would be read only when a library loads; :func:`ljump.threads.one_thread`
adds CasADi's own OpenBLAS, under the thrust and landing re-solves' IPOPT.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

from ljump.threads import one_thread

_P = ParamSpec("_P")
_R = TypeVar("_R")


def single_threaded(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """``function`` with every loaded BLAS and OpenMP pool limited to one thread while it
    runs (restored afterwards), so that a simulation repeats bit for bit."""

    @functools.wraps(function)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with one_thread():
            return function(*args, **kwargs)

    return wrapper


__all__ = ["single_threaded"]
