# How long a rollout horizon suits the Jackal preset (config.PRESET_WINDOWS): fuzzy-dwa on every
# tenth shared BARN world (30 worlds) with the paper's 3 s window and shorter ones.
#   fuzzydwa bench examples/campaigns/jackal-horizon.yaml --db jackal-horizon.sqlite --workers 2
#   fuzzydwa report jackal-horizon.sqlite --out out/jackal-horizon
name: jackal-horizon
description: fuzzy-dwa, Jackal, 30 BARN worlds, rollout horizons from 3 s down to 0.5 s
seeds: [0]
planners: [fuzzy-dwa]
sources:
  - {name: h3.0-101x101, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, window: {horizon_s: 3.0, max_samples_v: 101, max_samples_w: 101}}
  - {name: h1.5, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, window: {horizon_s: 1.5}}
  - {name: h1.0, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, window: {horizon_s: 1.0}}
  - {name: h1.0-31x31, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, window: {horizon_s: 1.0, max_samples_v: 31, max_samples_w: 31}}
  - {name: h0.7, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal}
  - {name: h0.6, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, window: {horizon_s: 0.6}}
  - {name: h0.5, type: barn, dir: ../../../shared/data/barn, worlds: "0-298:10",
     robot: jackal, window: {horizon_s: 0.5}}
