# Sensor unit S2 of the thesis (Sensor 2: f2 = 0.1004x - 1.1067, zero step 2052).
# On a Jetson, point the endpoints at the real devices:
#   servo:  serial:/dev/swarmloc/dxl?baud=1000000   (U2D2, udev/70-swarmloc.rules)
#   lidar:  i2c:/dev/i2c-1                          (or mcp2221: on a desk)
#   camera: v4l2:/dev/video0
# With sim: endpoints `swarmloc unit` simulates this unit's devices in the scenario's world.
unit: S2
swarm: lab
transport: {kind: mqtt, host: 127.0.0.1, port: 1883}
servo: {endpoint: "sim:", id: 1}
lidar:
  endpoint: "sim:"
  rate_hz: 20
  require_schedule: true
# latency_ms: written by `swarmloc camera latency --write` (the simulated camera: 5 + 25 ms)
camera: {endpoint: "sim:", width: 1920, height: 1080, exposure_ms: 10, latency_ms: 29.4}
detector: {rate_hz: 10, acquire_iterations: 3, particles: 4000}
# LiDAR model, σ tables and zero step: the thesis's Sensor 2 (configs/sensors/thesis-S2.yaml).
# A unit of your own: its own characterization file here (same keys, docs/runtime.md), or
# lidar.model from `swarmloc lidar characterize` plus angle_sigma_rad.
characterization: thesis-S2
measure: {readings_per_target: 10, lock_frames: 3, lock_error_rad: 0.004, target_timeout_s: 30}
# Colours left out are taken from the simulated world's landmarks (sim only); on hardware
# give them as {upper: {hue: [lo, hi], saturation: [..], value: [..]}, lower: {...}}.
targets:
  - {id: S1}
  - {id: S3}
sim: {scenario: fig-3.1, seed: 1}
