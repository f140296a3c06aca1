"""Studies: sweeps over any config key, run in parallel processes or on a Dask cluster.

- :mod:`ljump.studies.sweep`: the sweep file (base config, fixed ``set:`` overrides, grid or
  zipped ``sweep:`` blocks), expansion into :class:`~ljump.studies.sweep.Case` objects with
  stable ids, and validation of every case's config before anything runs.
- :mod:`ljump.studies.worker`: what one case computes (gait, thrust, landing) and the worker
  process that computes cases, one at a time, behind a pipe (so a hung case can be killed).
- :mod:`ljump.studies.executors`: a local pool of such worker processes, or a Dask cluster.
- :mod:`ljump.studies.store`: atomic case files, ``results.csv`` and resume.
- :mod:`ljump.studies.runner`: :func:`~ljump.studies.runner.run_sweep` ties them together.
- :mod:`ljump.studies.takeoff`, :mod:`ljump.studies.speed`: the paper's Figs 8-9 and the speed
  study, drawn from a sweep's case records (:mod:`ljump.studies.figures` names them).

Nothing here imports CasADi, Dask or matplotlib at module level.
"""
