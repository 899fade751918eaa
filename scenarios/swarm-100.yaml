# 100 units on robots driving random tours through a 25 x 25 m floor, about the density of
# `swarm` (0.16 units per m² against 0.14); 16 anchors with known poses stand on a ring. The
# robots, the LiDAR range and the estimator are those of `swarm`. Six landmark colours give 30
# distinct (top, bottom) pairs, so every look is worn by three or four units: the base's
# assignment and the tracker's gate must tell them apart by where they are.
name: swarm-100
description: A hundred moving units, sixteen known, localized continuously
seed: 100
world:
  room: {x_min: -1000, y_min: -1000, x_max: 26000, y_max: 26000}
swarm:
  count: 100
  known: 16
  area: [0, 0, 25000, 25000]
  speed_mm_s: 100
  waypoints: 8
estimator:
  plugin: tracker
  params: {velocity_tau_s: 20, heading_noise: 0.1, nonholonomic_noise: 1000, reinit_after: 15,
           bootstrap_window_s: 5, drop_sigma_mm: 1500}
experiment:
  kind: swarm
  duration_s: 300
  max_range_mm: 8000
