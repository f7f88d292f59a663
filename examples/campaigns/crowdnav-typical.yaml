# CrowdNav's crowds seen as a real robot sees them: realism typical (the people found in lidar
# scans by the tracker, localisation error, 0.1 s latency, a lagging base; docs/design.md,
# Realism), circle crossing, 5 ORCA people, CrowdNav's test cases 0-99, robot invisible.
#   fuzzydwa bench examples/campaigns/crowdnav-typical.yaml --db crowdnav-typical.sqlite --workers 2
#   python benchmarks/crowdnav_table.py crowdnav-typical.sqlite
name: crowdnav-typical
description: CrowdNav circle crossing, 5 ORCA people, test cases 0-99, invisible, realism typical
seeds: 100
realism: typical
planners:
  - fuzzy-dwa
  - name: fuzzy-dwa  # set for crowds as in crowdnav.yaml
    label: fuzzy-dwa-crowd
    params: {anticipation_s: 8, anticipation_penalty: 0.9, anticipation_growth_mps: 0.2,
             lane_penalty: 0, lane_detour_ratio: 0}
sources:
  - {type: crowd, name: invisible, scene: circle_crossing, human_num: 5, visible: false}
