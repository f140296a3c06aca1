"""``ljump bench``: side-by-side performance of ljump's optimizer, the paper's method and the
controller (issue #6).

- :mod:`ljump.bench.timing`: repeat a callable and keep median / min / max (:class:`Stats`).
- :mod:`ljump.bench.baseline`: the paper's method (single shooting + SLSQP, finite differences).
- :mod:`ljump.bench.cases`: what each row of the table measures.
- :mod:`ljump.bench.harness`: :func:`~ljump.bench.harness.run_bench` runs all rows in one process.
- :mod:`ljump.bench.report`: the printed table and ``bench.json``.

Nothing here imports CasADi, MuJoCo or scipy at module level.
"""
