# Nav2's MPPI beside the paper planners on all 150 BARN worlds, the paper robot and the Jackal,
# map known and unknown (issue 25; barn-all.yaml and barn-jackal.yaml with mppi added):
#   fuzzydwa bench examples/campaigns/peers-barn.yaml --db peers-barn.sqlite --workers 2
#   fuzzydwa report peers-barn.sqlite --out out/peers-barn --baseline mppi
name: peers-barn
description: 150 BARN worlds x mppi, fuzzy-dwa, astar-dwa, dwa, paper robot and Jackal, map known and unknown
seeds: [0]
planners: [mppi, fuzzy-dwa, astar-dwa, dwa]
sources:
  - {name: paper, type: barn, dir: ../../../shared/data/barn, worlds: all}
  - {name: jackal, type: barn, dir: ../../../shared/data/barn, worlds: all, robot: jackal}
  - {name: paper-unknown, type: barn, dir: ../../../shared/data/barn, worlds: all,
     map_known: false}
  - {name: jackal-unknown, type: barn, dir: ../../../shared/data/barn, worlds: all,
     robot: jackal, map_known: false}
