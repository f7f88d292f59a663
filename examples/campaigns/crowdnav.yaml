# CrowdNav's test set (Chen et al., "Crowd-Robot Interaction", ICRA 2019; vita-epfl/CrowdNav):
# circle crossing, 5 people steered by ORCA, its 500 test cases (seed i = CrowdNav's case i,
# NumPy seed 1000 + i), the robot invisible to the people and visible to them.
#   fuzzydwa bench examples/campaigns/crowdnav.yaml --db crowdnav.sqlite --workers 2
#   python benchmarks/crowdnav_table.py crowdnav.sqlite     # CrowdNav's measures + Table I
# Our planners drive CrowdNav's unicycle (robot preset `crowdnav`) at their own 0.1 s control
# period; the people decide every 0.25 s as in CrowdNav. `orca` is the robot ORCA policy on the
# same unicycle (its holonomic calibration is crowdnav-orca.yaml). Settings from CrowdNav's
# env.config (../../../shared/data/crowdnav/env.config holds it; the entry's keys win).
name: crowdnav
description: CrowdNav circle crossing, 5 ORCA people, 500 test cases, invisible and visible robot
seeds: 500
planners:
  - fuzzy-dwa
  # fuzzy-dwa set for crowds (the preset; chosen on CrowdNav's validation cases 0-99, seeds
  # 0-99, not these; docs/performance.md, Issue 26): anticipation of the people's straight
  # walks 8 s ahead, discs grown 0.2 m/s, and no lanes (a crowd's wake is where it is safe to
  # be). `fuzzydwa planners --params fuzzy-dwa-crowd` lists its settings.
  - fuzzy-dwa-crowd
  - dwa
  - astar-dwa
  # Nav2's MPPI (issue 25), the planner Nav2 users pick today
  - mppi
  - {name: orca, params: {recovery: {enabled: false}, compensation: false}}
sources:
  - {type: crowd, name: invisible, scene: circle_crossing, human_num: 5, visible: false}
  - {type: crowd, name: visible, scene: circle_crossing, human_num: 5, visible: true}
