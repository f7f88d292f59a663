"""The fused cycle: the sampled planner's cycle compiled (:mod:`~fuzzydwa.planning.fused.cycle`)."""
