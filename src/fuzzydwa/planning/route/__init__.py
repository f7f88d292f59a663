"""The global route: exact octile A*, key sub-goals, and the route follower built on them.

* :mod:`~fuzzydwa.planning.route.astar`: A* on the inflated known map.
* :mod:`~fuzzydwa.planning.route.subgoals`: key sub-goals of a path, and tracking along it.
* :mod:`~fuzzydwa.planning.route.following`: ``RouteFollower`` (switching, line of sight,
  replanning, rejoining).
"""
