"""The built-in parts a sampled planner is assembled from.

Their contracts and registries are in :mod:`fuzzydwa.planning.core.parts`.

* :mod:`~fuzzydwa.planning.parts.critics`: the critics (``CRITICS``), each with its compiled term.
* :mod:`~fuzzydwa.planning.parts.weighting`: weight policies (``WEIGHTINGS``: fixed, fuzzy).
* :mod:`~fuzzydwa.planning.parts.targeting`: target policies (``TARGETS``: goal, route).
* :mod:`~fuzzydwa.planning.parts.lanes`: the lane memory, a factor on each sample's total.
"""
