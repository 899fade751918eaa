# Thesis §5.3: inter-calibration of Sensor 2 against Sensor 1 at the calibrated poses of
# Table 5.2, five trials, with 1, 50 and 100 measurements (Tables 5.4-5.6). Only one LiDAR
# fires at a time (the two interfere when facing each other, §5.3.1).
# Table 5.2 prints Sensor 1's trial-3 y as 1539.0; with 1359.0 the poses reproduce Table 5.3's
# 4663.9 mm and -0.4323 / 1.3387 rad, so 1539.0 is a transposition typo and 1359.0 is used.
name: thesis-5.3
description: Five inter-calibration trials at the Table 5.2 poses
seed: 53
world:
  room: {x_min: -1500, y_min: -1500, x_max: 11500, y_max: 4500}
units:
  - {id: S1, known: true, colours: [green, yellow], noise: thesis-S1, servo_zero_step: 2037, pose: [2571.6, 1079.4, -0.8113]}
  - {id: S2, known: false, colours: [cyan, magenta], noise: thesis-S2, servo_zero_step: 2052, pose: [11.2, 1151.5, 0.3435]}
trials:
  - {name: trial-1, poses: {S1: [2571.6, 1079.4, -0.8113], S2: [11.2, 1151.5, 0.3435]}}
  - {name: trial-2, poses: {S1: [3480.8, 2540.9, -1.8989], S2: [6.4, 1160.6, 0.3371]}}
  - {name: trial-3, poses: {S1: [4621.5, 1359.0, -2.4650], S2: [131.8, 95.8, -1.0644]}}
  - {name: trial-4, poses: {S1: [6752.7, 889.9, -2.1762], S2: [124.5, 102.8, -1.0685]}}
  - {name: trial-5, poses: {S1: [9420.6, 2919.9, -1.8347], S2: [120.7, 104.6, -1.070]}}
experiment:
  kind: inter_calibration
  known: S1
  unknown: S2
  measurement_counts: [1, 50, 100]
