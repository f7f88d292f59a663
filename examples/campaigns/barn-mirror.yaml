# The 150 shared BARN worlds reflected across their start-goal line (`mirror: true`): the same
# start, goal and reference paths, obstacle layouts that nothing was tuned on. A held-out check
# of results chosen on barn-all.yaml (the three paper planners, paper robot, one seed):
#   fuzzydwa bench examples/campaigns/barn-mirror.yaml --db barn-mirror.sqlite --workers 2
#   fuzzydwa report barn-mirror.sqlite --out out/barn-mirror --baseline dwa
name: barn-mirror
description: 150 mirrored BARN worlds x fuzzy-dwa, astar-dwa, dwa
seeds: [0]
planners: [fuzzy-dwa, astar-dwa, dwa]
sources:
  - type: barn
    dir: ../../../shared/data/barn
    worlds: all
    mirror: true
