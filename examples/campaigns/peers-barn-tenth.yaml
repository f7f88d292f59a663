# Nav2's MPPI beside the paper planners on every tenth BARN world (30 of 300), the paper robot
# and the Jackal, map known and unknown (issue 25; a quick cut of peers-barn.yaml):
#   fuzzydwa bench examples/campaigns/peers-barn-tenth.yaml --db peers-barn-tenth.sqlite --workers 2
#   fuzzydwa report peers-barn-tenth.sqlite --out out/peers-barn-tenth --baseline mppi
name: peers-barn-tenth
description: 30 BARN worlds x mppi, fuzzy-dwa, astar-dwa, dwa, paper robot and Jackal, map known and unknown
seeds: [0]
planners: [mppi, fuzzy-dwa, astar-dwa, dwa]
sources:
  - {name: paper, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10"}
  - {name: jackal, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal}
  - {name: paper-unknown, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     map_known: false}
  - {name: jackal-unknown, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, map_known: false}
