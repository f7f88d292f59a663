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
  - fuzzy-dwa-crowd  # fuzzy-dwa set for crowds, as in crowdnav.yaml
sources:
  - {type: crowd, name: invisible, scene: circle_crossing, human_num: 5, visible: false}
