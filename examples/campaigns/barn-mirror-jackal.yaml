# The mirrored BARN worlds (`mirror: true`, see barn-mirror.yaml) with the Jackal: its disc
# preset and its 0.508 x 0.430 m rectangle, fuzzy-dwa, one seed (300 runs, about 1 min):
#   fuzzydwa bench examples/campaigns/barn-mirror-jackal.yaml --db barn-mirror-jackal.sqlite --workers 2
name: barn-mirror-jackal
description: 150 mirrored BARN worlds x fuzzy-dwa with the Jackal disc and rectangle
seeds: [0]
planners: [fuzzy-dwa]
sources:
  - type: barn
    name: jackal
    dir: ../../../shared/data/barn
    worlds: all
    mirror: true
    robot: jackal
  - type: barn
    name: jackal-rect
    dir: ../../../shared/data/barn
    worlds: all
    mirror: true
    robot: jackal-rect
