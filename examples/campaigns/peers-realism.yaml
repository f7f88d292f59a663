# Nav2's MPPI beside the paper planners under realism (issue 25): dynamic.yaml's random
# worlds (20 worlds x 3 seeds, 4 moving obstacles) with the typical and the harsh preset
# (lidar tracks, pose noise, latency, a lagging base; docs/design.md, Realism). Every planner
# runs behind the compensation layer (the default).
#   fuzzydwa bench examples/campaigns/peers-realism.yaml --db peers-realism.sqlite --workers 2
#   fuzzydwa report peers-realism.sqlite --out out/peers-realism --baseline mppi
name: peers-realism
description: moving obstacles under realism typical and harsh x mppi, fuzzy-dwa, astar-dwa, dwa
seeds: [0, 1, 2]
planners: [mppi, fuzzy-dwa, astar-dwa, dwa]
sources:
  - type: random
    name: typical
    realism: typical
    worlds: 20
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: harsh
    realism: harsh
    worlds: 20
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
