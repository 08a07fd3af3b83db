"""Prognostics: RUL and wear-state estimation from the envelope features.

* :mod:`agents.prognostics.metrics`: RMSE, MAE, PHM08, Saxena's RA/CRA, alpha-lambda,
  prognostic horizon, convergence; Coble & Hines feature quality; bootstrap CIs.
* :mod:`agents.prognostics.windows`: rul-datasets-style windows and a torch ``Dataset``.
* :mod:`agents.prognostics.transform`: log + standardise normalisation fitted on training units.
* :mod:`agents.prognostics.regressors`: torch MLP and GRU regressors (clearance, capped RUL).
* :mod:`agents.prognostics.health_index`: the classical fused-HI + exponential-fit baseline.
* :mod:`agents.prognostics.cli`: the ``fit-rul`` and ``evaluate-rul`` subcommands.

Submodules are imported on use (torch only loads with the regressors).
"""
