# 20 units on robots driving random tours through a 12 x 12 m area; four anchors with
# known poses stand on a ring; the rest are localized continuously.
name: swarm
description: Twenty moving units, four known, localized continuously
seed: 20
world:
  room: {x_min: -1000, y_min: -1000, x_max: 13000, y_max: 13000}
swarm:
  count: 20
  known: 4
  area: [0, 0, 12000, 12000]
  speed_mm_s: 100
  waypoints: 8
experiment:
  kind: swarm
  duration_s: 300
  max_range_mm: 8000
