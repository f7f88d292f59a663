# The speed check of issue 26: one planner (fuzzy-dwa-crowd) on CrowdNav's 500 test cases,
# circle crossing, 5 ORCA people, robot invisible (crowdnav.yaml's first source).
#   fuzzydwa bench examples/campaigns/crowdnav-speed.yaml --db crowdnav-speed.sqlite --workers 2
#   python benchmarks/crowdnav_table.py crowdnav-speed.sqlite
# Its runs are crowdnav.yaml's fuzzy-dwa-crowd runs on that source.
name: crowdnav-speed
description: fuzzy-dwa-crowd on CrowdNav's 500 test cases, 5 ORCA people, invisible robot
seeds: 500
planners: [fuzzy-dwa-crowd]
sources:
  - {type: crowd, name: invisible, scene: circle_crossing, human_num: 5, visible: false}
