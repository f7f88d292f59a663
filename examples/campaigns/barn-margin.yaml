# The safety margin's default (RobotConfig.safety_margin_m): fuzzy-dwa on all 150 shared BARN
# worlds, paper robot, with margins of 0 (none), 0.05, 0.1 (the default) and 0.15 m.
#   fuzzydwa bench examples/campaigns/barn-margin.yaml --db barn-margin.sqlite --workers 2
#   fuzzydwa report barn-margin.sqlite --out out/barn-margin
name: barn-margin
description: fuzzy-dwa on 150 BARN worlds with safety margins 0, 0.05, 0.1 and 0.15 m
seeds: [0]
planners: [fuzzy-dwa]
sources:
  - {name: margin-0.00, type: barn, dir: ../../../shared/data/barn, worlds: all,
     robot: {safety_margin_m: 0.0}}
  - {name: margin-0.05, type: barn, dir: ../../../shared/data/barn, worlds: all,
     robot: {safety_margin_m: 0.05}}
  - {name: margin-0.10, type: barn, dir: ../../../shared/data/barn, worlds: all}
  - {name: margin-0.15, type: barn, dir: ../../../shared/data/barn, worlds: all,
     robot: {safety_margin_m: 0.15}}
