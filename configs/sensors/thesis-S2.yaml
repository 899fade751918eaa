# Sensor 2 of the thesis (the Jetson TX2 unit), its characterization of §3.4.2. The one
# definition of this unit: the simulator's noise, the LiDAR twin of
# `swarmloc lidar --sim --sim-unit S2` and the unit's own range/bearing model are all read from
# this file (embedded at build time).
unit: S2
lidar:
  # §3.4.2.1: d_M[cm] = k * d[mm] + b, the fitted line f2(x) = 0.1004x - 1.1067 (Fig. 3.15b).
  k: 0.1004
  b: -1.1067
  # σ_dM [cm] by true distance [mm] (Fig. 3.16), the same shape as Sensor 1's and smaller
  # "over most of the characterized range" (§3.4.2.1). Read off, not published numbers.
  sigma_cm:
    - [404.8, 6.5]
    - [709.6, 2.4]
    - [1014.4, 1.0]
    - [2033.0, 1.3]
    - [3052.0, 1.7]
    - [4062.4, 2.5]
    - [5080.0, 2.1]
    - [6196.0, 3.4]
    - [7214.0, 2.9]
    - [8634.4, 4.5]
    - [10158.4, 4.1]
  # Sensor 2 showed no 1 cm weak-return outliers in §5.1.2; a small rate keeps them possible.
  weak_return_rate: 0.002
angle:
  # σθ [rad] by distance [mm] (Fig. 3.20); the thesis does not rank the units on angle
  # (§5.1.2: both "approximately within the same range"). Read off, not published numbers.
  sigma_rad:
    - [304.8, 0.0050]
    - [609.6, 0.0026]
    - [1219.2, 0.0019]
    - [2438.4, 0.0020]
    - [3657.6, 0.0021]
    - [4876.8, 0.0022]
    - [6096.0, 0.0024]
    - [7315.2, 0.0027]
    - [8534.4, 0.0030]
servo:
  # The encoder step read at 0 rad after the offset calibration of §3.4.2.2.
  zero_step: 2052
