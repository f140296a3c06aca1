"""Small helpers that let template functions accept CasADi symbols or NumPy numbers.

Symbolic (SX/MX) in -> same type out; numeric (float, list, ndarray, DM) in -> NumPy out.
"""

from __future__ import annotations

from typing import Any, Union

import casadi as ca
import numpy as np

Symbolic = Union[ca.SX, ca.MX]
ArrayLike = Any  # float | Sequence[float] | np.ndarray | ca.DM | ca.SX | ca.MX


def is_symbolic(*values: ArrayLike) -> bool:
    """True if any argument is a CasADi SX or MX expression."""
    return any(isinstance(v, (ca.SX, ca.MX)) for v in values)


def to_casadi(value: ArrayLike) -> Any:
    """Return ``value`` as a CasADi matrix (SX/MX kept, numbers become a DM column)."""
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        return value
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return ca.DM(float(arr))
    if arr.ndim == 1:
        return ca.DM(arr.reshape(-1, 1))
    return ca.DM(arr)


def to_output(value: Any, symbolic: bool) -> Any:
    """Return symbolic values unchanged; numeric ones as float (1x1) or NumPy array.

    Column/row vectors become 1-D arrays, matrices stay 2-D.
    """
    if symbolic:
        return value
    arr = np.array(ca.DM(value), dtype=float)
    if arr.size == 1:
        return float(arr.reshape(-1)[0])
    if arr.ndim == 2 and 1 in arr.shape:
        return arr.reshape(-1)
    return arr


def vec3(a: Any, b: Any, c: Any) -> Any:
    """Column 3-vector from three CasADi/number scalars."""
    return ca.vertcat(a, b, c)
