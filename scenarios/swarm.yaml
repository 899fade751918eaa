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
# Moving units need an estimator with a motion model: the EKF of plugins/tracker. Its
# velocity reverts to zero with tau = 20 s (a robot that stops at its waypoints; a starved
# track then drifts at most v·tau ≈ 2 m instead of coasting on), its heading follows the
# robots' 0.6 rad/s on-the-spot turns (heading_noise), the robots drive differentially (they
# never move sideways: nonholonomic_noise ties each heading to its track's motion between
# visits, docs/estimators.md), and one visit's 10 readings cannot
# restart a track on their own (reinit_after 15). A unit nobody has placed is placed from two
# of its readings of placed units up to 5 s apart, or its early readings replayed once someone
# places it (bootstrap_window_s); a track starved past 1.5 m is dropped, so the base has the unit
# searched for again (drop_sigma_mm). `swarmloc sim --plugin NAME` overrides it.
estimator:
  plugin: tracker
  params: {velocity_tau_s: 20, heading_noise: 0.1, nonholonomic_noise: 1000, reinit_after: 15,
           bootstrap_window_s: 5, drop_sigma_mm: 1500}
experiment:
  kind: swarm
  duration_s: 300
  max_range_mm: 8000
