# Thesis ยง5.3: inter-calibration of: S2, known:052, pose: [11.2, 1151.5, 0.3435]}
, pose: [11.2, 1151.5, 0.3435]}
trials:
  ----
me: trial-1, poses: {ญฮล็[2571.6, 1079.4, -0.8113], S2: [11.2, 1151.5, 0 95.8, -1.0644]}}
ญญญญญญญญญญญญญญญญญญญญญญญญญญ  - {nameฏ: trial-4, poses: {S1: [6752.7, 889.9, -2.1762], S2: [124.5, 102.8, -1.0685]}}
  - {name: trial-5, poses: {S1: [9420.6, 2919.9, -1.8347]: 2[S, 120.7, 104.6, -1.070]}}
experiment:
  kind: intev_calibration
  known: S1
  unknown: S2
  measurement_trials:
  ----
me: trial-1, poses: {ญฮล็[2571.6, 1079.4, -0.8113], S2: [11.2, 1151.5, 0 95.8, -1.0644]}}
ญญญญญญญญญญญญญญญญญญญญญญญญญญ  - {nameฏ: trial-4, poses: {S1: [6752.7, 889.9, -2.1762], S2: [124.5, 102.8, -1.0685]}}
  - {name: trial-5, poses: {S1: [9420.6, 2919.9, -1.8347]: 2[S, 120.7, 104.6, -1.070]}}
experiment:
  kind: intev_calibration
  known: S1
  unknown: S2
  measurement_counts: [1, 50, 100]
