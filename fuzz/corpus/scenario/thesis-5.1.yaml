# Thesis §5.1: individual and collaborative position estimation of a stationary landmark.
# Two units on the y axis (Table 5.1: calibrated poses are the simulator truth, approximated
# ones what the tiles suggest); the landmark visits a 15 x 6 grid every two tiles (609.6 mm),
# tangent to tile corners (+53 mm offsets), 10 measurements per position (§5.1.1).
name: thesis-5.1
description: Stationary landmark at 90 grid positions, two units, four trials (Table 5.1)
seed: 51
world:
  tile_mm: 304.8
  room: {x_min: -1500, y_min: -1500, x_max: 11500, y_max: 4200}
units:
  - {id: S1, known: true, colours: [green, yellow], noise: thesis-S1, servo_zero_step: 2037, pose: [-91.6, -104.2, -0.0074]}
  - {id: S2, known: true, colours: [cyan, magenta], noise: thesis-S2, servo_zero_step: 2052, pose: [-91.0, 498.2, 0.0190]}
landmarks:
  - {id: L1, colours: [red, blue], position: [662.6, -251.8]}
trials:
  - name: trial-1
    poses: {S1: [-91.6, -104.2, -0.0074], S2: [-91.0, 498.2, 0.0190]}
    approx_poses: {S1: [-100, -100, 0], S2: [-100, 509.6, 0]}
  - name: trial-2
    poses: {S1: [-92.5, -96.4, -0.0100], S2: [-98.3, 1112.0, 0.0171]}
    approx_poses: {S1: [-100, -100, 0], S2: [-100, 1119.2, 0]}
  - name: trial-3
    poses: {S1: [-91.2, -97.7, -0.0089], S2: [-100.4, 1719.4, 0.0182]}
    approx_poses: {S1: [-100, -100, 0], S2: [-100, 1728.8, 0]}
  - name: trial-4
    poses: {S1: [-89.2, -98.8, -0.0077], S2: [-98.4, 2334.9, 0.0141]}
    approx_poses: {S1: [-100, -100, 0], S2: [-100, 2338.4, 0]}
experiment:
  kind: stationary_grid
  landmark: L1
  # x: 2..30 tiles out (+53 mm), y: -1..9 tiles (-53 mm), both every second tile.
  grid: {x0: 662.6, dx: 609.6, nx: 15, y0: -251.8, dy: 609.6, ny: 6}
  measurements_per_position: 10
  max_range_mm: 8000
