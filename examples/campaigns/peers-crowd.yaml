# crowdnav.yaml with Nav2's MPPI beside the paper planners (issue 25): CrowdNav's circle
# crossing with 5 ORCA people on its 500 test cases, the robot invisible to them and visible.
#   fuzzydwa bench examples/campaigns/peers-crowd.yaml --db peers-crowd.sqlite --workers 2
#   python benchmarks/crowdnav_table.py peers-crowd.sqlite --pair fuzzy-dwa-crowd,mppi
# fuzzy-dwa-crowd is the crowd campaigns' planner for people (crowdnav.yaml); fuzzy-dwa, the
# default, stays beside it.
name: peers-crowd
description: CrowdNav circle crossing, 5 ORCA people, 500 test cases x mppi, fuzzy-dwa, fuzzy-dwa-crowd, astar-dwa, dwa
seeds: 500
planners: [mppi, fuzzy-dwa, fuzzy-dwa-crowd, astar-dwa, dwa]
sources:
  - {type: crowd, name: invisible, scene: circle_crossing, human_num: 5, visible: false}
  - {type: crowd, name: visible, scene: circle_crossing, human_num: 5, visible: true}
