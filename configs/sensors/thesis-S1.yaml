# Sensor 1 of the thesis (the Jetson Nano unit), its characterization of §3.4.2. The one
# definition of this unit: the simulator's noise, the LiDAR twin of
# `swarmloc lidar --sim --sim-unit S1` and the unit's own range/bearing model are all read from
# this file (embedded at build time).
unit: S1
lidar:
  # §3.4.2.1: d_M[cm] = k * d[mm] + b, the fitted line f1(x) = 0.1007x + 2.6578 (Fig. 3.15a).
  k: 0.1007
  b: 2.6578
  # σ_dM [cm] of one reading by true distance [mm], linearly interpolated (Fig. 3.16). The
  # figure is only plotted, so these values follow what the text states about it: large below
  # the 500 mm minimum range, the minimum near 1014.4 mm, then rising with distance with local
  # maxima near 4062.4, 6196 and 8634.4 mm; above Sensor 2 over most of the range; ~2.5 cm
  # within 5 m (the manufacturer's accuracy, §3.2.2). Read off, not published numbers.
  sigma_cm:
    - [404.8, 7.5]
    - [709.6, 3.0]
    - [1014.4, 1.3]
    - [2033.0, 1.7]
    - [3052.0, 2.1]
    - [4062.4, 3.0]
    - [5080.0, 2.6]
    - [6196.0, 4.2]
    - [7214.0, 3.6]
    - [8634.4, 5.5]
    - [10158.4, 5.0]
  # Chance that a return off the cylinder at 5 m reads the 1 cm no-signal value (scaled by
  # (d / 5 m)^2 in the simulator): only Sensor 1 produced these negative outliers (§5.1.2).
  weak_return_rate: 0.01
angle:
  # σθ [rad] of one bearing reading by distance [mm] (Fig. 3.20), at the 609.6 mm landmark
  # steps of Fig. 3.18. Per the text of §3.4.2.2: larger below 500 mm, beyond it no clear
  # trend but a slight rise, the highest about 0.003 rad. Read off, not published numbers.
  sigma_rad:
    - [304.8, 0.0045]
    - [609.6, 0.0024]
    - [1219.2, 0.0018]
    - [2438.4, 0.0019]
    - [3657.6, 0.0020]
    - [4876.8, 0.0021]
    - [6096.0, 0.0023]
    - [7315.2, 0.0026]
    - [8534.4, 0.0030]
servo:
  # The encoder step read at 0 rad after the offset calibration of §3.4.2.2.
  zero_step: 2037
