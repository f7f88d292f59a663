# All 150 shared BARN worlds with the Jackal preset (2 m/s, 10 m/s^2, its 0.7 s window):
#   fuzzydwa bench examples/campaigns/barn-jackal.yaml --db barn-jackal.sqlite --workers 2
#   fuzzydwa report barn-jackal.sqlite --out out/barn-jackal
name: barn-jackal
description: 150 BARN worlds x fuzzy-dwa, astar-dwa, dwa with the Jackal preset
seeds: [0]
planners: [fuzzy-dwa, astar-dwa, dwa]
sources:
  - type: barn
    dir: ../../../shared/data/barn
    worlds: all
    robot: jackal
