"""Running: a run is a resolved scenario, a controller and a place in a store; a sweep is many.

:mod:`~spacectl.run.plan` plans them (:class:`~spacectl.run.plan.Plan` of
:class:`~spacectl.run.worker.Job`), :mod:`~spacectl.run.execute` executes a plan on one of the
:mod:`~spacectl.run.executors` (threads for ``spacectl run`` and :func:`spacectl.run_scenarios`, processes or
Dask for ``spacectl sweep``), each run made by :func:`~spacectl.run.worker.make_run`: simulated
(:mod:`~spacectl.run.simulation`) and stored (:mod:`~spacectl.run.record`), its
:class:`~spacectl.run.worker.Outcome` returned. Also: sweeps expanded (:mod:`~spacectl.run.expand`),
interrupts as requests (:mod:`~spacectl.run.interrupts`) and the exit statuses (:mod:`~spacectl.run.exits`).
"""
