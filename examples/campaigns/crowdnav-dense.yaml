# CrowdNav's crowds made harder: 10 and 20 people on the circle, and square crossing (5 people),
# robot invisible; CrowdNav's first 100 test cases each (no published row to meet).
#   fuzzydwa bench examples/campaigns/crowdnav-dense.yaml --db crowdnav-dense.sqlite --workers 2
#   python benchmarks/crowdnav_table.py crowdnav-dense.sqlite
name: crowdnav-dense
description: CrowdNav with 10 and 20 ORCA people and square crossing, invisible robot
seeds: 100
planners:
  - fuzzy-dwa
  - fuzzy-dwa-crowd  # fuzzy-dwa set for crowds, as in crowdnav.yaml
  - dwa
  - astar-dwa
  - {name: orca, params: {recovery: {enabled: false}, compensation: false}}
sources:
  - {type: crowd, name: circle-10, human_num: 10}
  - {type: crowd, name: circle-20, human_num: 20}
  - {type: crowd, name: square-5, scene: square_crossing, human_num: 5}
