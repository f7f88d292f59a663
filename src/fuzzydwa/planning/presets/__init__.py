"""The sampled planner and the planners built from it, and building any planner by name.

* :mod:`~fuzzydwa.planning.presets.local`: ``SampledLocalPlanner``, one loop assembled from
  parts (``sampled``).
* :mod:`~fuzzydwa.planning.presets.dwa`, :mod:`~fuzzydwa.planning.presets.astar_dwa`,
  :mod:`~fuzzydwa.planning.presets.fuzzy_dwa`: the paper's three planners as presets (factories,
  not subclasses); :mod:`~fuzzydwa.planning.presets.orca`: the ORCA baseline.
* :mod:`~fuzzydwa.planning.presets.settings`: every setting of fuzzy-dwa with its provenance.
* :mod:`~fuzzydwa.planning.presets.factory`: ``make_planner(name, robot, window, params)``, a
  registered planner inside the wrappers (:mod:`fuzzydwa.planning.wrappers`).
"""
