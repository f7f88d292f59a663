"""Layers that wrap any planner (``PlannerLayer``), without knowing which.

* :mod:`~fuzzydwa.planning.wrappers.recovery`: stuck and oscillation detection with recovery
  behaviours.
* :mod:`~fuzzydwa.planning.wrappers.compensation`: pose and obstacle filters and latency
  compensation, outside the recovery layer.
"""
