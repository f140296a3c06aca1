"""Symbolic CasADi template models of the paper's Section II.

Modules: :mod:`params` (Table I constants), :mod:`quat` (quaternion helpers),
:mod:`slip3d` (point-mass 3D-SLIP stance), :mod:`leg_extension` (eqs 1-4),
:mod:`long_jump` (eqs 5-8, Table II), :mod:`flight` (closed-form ballistic flight) and
:mod:`touchdown` (eq 12 foot placement and the flight -> stance maps) and
:mod:`registry` (model name -> stance Function, state names/units).

Only CasADi and NumPy are used here; no discretization code lives in this package.
"""

from __future__ import annotations

from ljump.templates.params import ModelParams

__all__ = ["ModelParams"]
