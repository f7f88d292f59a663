# All 150 BARN worlds of ../shared/data/barn with the three paper planners, one seed
# (the worlds are static; the simulator is deterministic). The issue's scale target:
#   fuzzydwa bench examples/campaigns/barn-all.yaml --db barn.sqlite --workers 2
#   fuzzydwa report barn.sqlite --out out/barn --baseline dwa
name: barn-all
description: 150 BARN worlds x fuzzy-dwa, astar-dwa, dwa
seeds: [0]
planners: [fuzzy-dwa, astar-dwa, dwa]
sources:
  - type: barn
    dir: ../../../shared/data/barn
    worlds: all
