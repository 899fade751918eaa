# Thesis §5.2: a landmark on a Turtlebot3 (mounted at [-220.8, 0] mm in the robot frame)
# follows a zig-zag along the floor tile lines, stopping and turning at each corner, at a
# maximum speed of 0.10 and then 0.15 m/s; two static units track it individually.
name: thesis-5.2
description: Landmark on a robot following a zig-zag at 0.10 and 0.15 m/s (Fig. 5.21-5.23)
seed: 52
world:
  room: {x_min: -1500, y_min: -1500, x_max: 11500, y_max: 4200}
units:
  - {id: S1, known: true, colours: [green, yellow], noise: thesis-S1, pose: [-91.6, -104.2, -0.0074]}
  - {id: S2, known: true, colours: [cyan, magenta], noise: thesis-S2, pose: [-98.3, 1112.0, 0.0171]}
landmarks:
  - {id: L1, colours: [red, blue]}
robots:
  - id: R1
    carries: L1
    mount_mm: [-220.8, 0]
    path:
      # Lower left to lower right of the map, legs across the room every four tiles.
      zigzag: {start: [914.4, -609.6], leg_mm: 2438.4, step_mm: 1219.2, legs: 8}
      max_speed_mm_s: 100
      accel_mm_s2: 100
      turn_rate_rad_s: 0.6
      dwell_s: 1.0
experiment:
  kind: tracking
  landmark: L1
  robot: R1
  speeds_mm_s: [100, 150]
  sample_hz: 20
  max_range_mm: 6000
