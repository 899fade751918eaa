# A small moving swarm for the replay tests and docs/replay.md's example log
# (tests/data/swarm-small.log.jsonl, written by `swarmloc sim --scenario` on this file): six
# units on robots in a 5 x 5 m area, two of them known, 30 s, the `swarm` scenario's tracker.
name: swarm-small
description: Six moving units, two known, for the replay tests
seed: 20
world:
  room: {x_min: -1000, y_min: -1000, x_max: 6000, y_max: 6000}
swarm:
  count: 6
  known: 2
  area: [0, 0, 5000, 5000]
  speed_mm_s: 100
  waypoints: 4
estimator:
  plugin: tracker
  params: {velocity_tau_s: 20, heading_noise: 0.1, nonholonomic_noise: 1000, reinit_after: 15,
           bootstrap_window_s: 5, drop_sigma_mm: 1500}
experiment:
  kind: swarm
  duration_s: 30
  max_range_mm: 8000
