# CrowdNav's crowds made harder: 10 and 20 people on the circle, and square crossing (5 people),
# robot invisible; CrowdNav's first 100 test cases each (no published row to meet).
#   fuzzydwa bench examples/campaigns/crowdnav-dense.yaml --db crowdnav-dense.sqlite --workers 2
#   python benchmarks/crowdnav_table.py crowdnav-dense.sqlite
name: crowdnav-dense
description: CrowdNav with 10 and 20 ORCA people and square crossing, invisible robot
seeds: 100
planners:
  - fuzzy-dwa
  - name: fuzzy-dwa  # set for crowds as in crowdnav.yaml
    label: fuzzy-dwa-crowd
    params: {anticipation_s: 8, anticipation_penalty: 0.9, anticipation_growth_mps: 0.2,
             lane_penalty: 0, lane_detour_ratio: 0}
  - dwa
  - astar-dwa
  - {name: orca, params: {recovery: {enabled: false}, compensation: false}}
sources:
  - {type: crowd, name: circle-10, human_num: 10}
  - {type: crowd, name: circle-20, human_num: 20}
  - {type: crowd, name: square-5, scene: square_crossing, human_num: 5}
