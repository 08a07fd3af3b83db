"""Evaluation protocol of the RL agents and baselines (issue 15).

* :mod:`.runner`: reproducible rollouts of batched policies on a fixed list of units
  (the vector env where it applies, the single env otherwise), per-unit KPIs;
* :mod:`.stats`: interquartile mean, stratified bootstrap confidence intervals,
  probability of improvement;
* :mod:`.baselines`: best constant set-point, tuned knock-threshold derating, the
  per-unit oracle and random, each tuned on training units only;
* :mod:`.protocol`: the held-out evaluation, KPI tables and ``summary.json``;
* :mod:`.figures`: per-unit scatter, learning curves, trajectories;
* :mod:`.cli`: ``bigend evaluate``.

The submodules are not imported here, so that ``agents.train`` can use
:mod:`.runner` without importing the protocol (which imports ``agents.train``).
The protocol is described in ``docs/evaluation.md``.
"""
