"""The planning core: the contracts every planner and part is written against, and the window.

* :mod:`~fuzzydwa.planning.core.base`: ``Problem``, ``Observation``, ``Decision``, the ``Planner``
  protocol and ``PlannerLayer``.
* :mod:`~fuzzydwa.planning.core.parts`: the parts' contracts (``Critic``, ``WeightPolicy``,
  ``TargetPolicy``, ``Cycle``, ``FusedTerm``) and their registries (``CRITICS``, ``WEIGHTINGS``,
  ``TARGETS``, ``PLANNERS``).
* :mod:`~fuzzydwa.planning.core.window`: the dynamic window: sampling, rollouts, clearance, the
  braking and evasive continuations, ``RolloutBatch``.
* :mod:`~fuzzydwa.planning.core.prediction`: how the window predicts moving obstacles
  (``PREDICTORS``).
* :mod:`~fuzzydwa.planning.core.scoring`: ``score()``: normalise, weigh, pick.
"""
