# Thesis Fig. 3.1: five units; Sensor 1 and Sensor 4 are known, 2 and 3 are estimated from
# them, 3 is improved with 2, and 5 is reached through 3 (§3.1). The figure gives no
# coordinates: these poses keep every measured pair within the 8 m working range.
name: fig-3.1
description: Five-unit network, two known, three estimated collaboratively
seed: 31
world:
  room: {x_min: -2000, y_min: -2000, x_max: 9000, y_max: 7000}
units:
  - {id: S1, known: true,  colours: [red, blue],      noise: thesis-S1, pose: [0, 0, 0.6]}
  - {id: S2, known: false, colours: [green, yellow],  noise: thesis-S2, pose: [2500, 1800, -2.2]}
  - {id: S3, known: false, colours: [cyan, magenta],  noise: thesis-S1, pose: [3200, -300, 2.9]}
  - {id: S4, known: true,  colours: [orange, purple], noise: thesis-S2, pose: [5000, 2500, -2.6]}
  - {id: S5, known: false, colours: [pink, green],    noise: thesis-S2, pose: [6200, -1200, 2.4]}
experiment:
  kind: network
  rounds: 20
  max_range_mm: 8000
