"""A port of Nav2's MPPI controller (ros-navigation/navigation2, ``nav2_mppi_controller``).

* :mod:`~fuzzydwa.planning.mppi.utils`: the helpers of Nav2's ``tools/utils.hpp`` (angles, the
  furthest reached path point, path validity, Savitzky-Golay smoothing, column shifts);
* :mod:`~fuzzydwa.planning.mppi.models`: Nav2's three motion models (``diff_drive``,
  ``omni``, ``ackermann``), with the velocity prediction and trajectory integration;
* :mod:`~fuzzydwa.planning.mppi.critics`: the eight critics of nav2_bringup's
  ``nav2_params.yaml``, registered parts (:data:`fuzzydwa.planning.core.parts.CRITICS`) usable by
  ``planner: sampled`` too;
* :mod:`~fuzzydwa.planning.mppi.optimizer`: the optimiser (noise, rollouts, critics, the
  control-effort term, the softmax update, smoothing, constraints, the shift between cycles);
* :mod:`~fuzzydwa.planning.mppi.planner`: the planner ``mppi`` (the path handler on our A*
  route, the local costmap, the fallback), registered in
  :data:`~fuzzydwa.planning.core.parts.PLANNERS`.

Written from Nav2's source and tests (Apache-2.0), not copied: the arithmetic is the same, the
code is numpy and numba.
"""
