# Sensor unit S1 of the thesis (Sensor 1: f1 = 0.1007x + 2.6578, zero step 2037).
# On a Jetson, point the endpoints at the real devices:
#   servo:  serial:/dev/swarmloc/dxl?baud=1000000   (U2D2, udev/70-swarmloc.rules)
#   lidar:  i2c:/dev/i2c-1                          (or mcp2221: on a desk)
#   camera: v4l2:/dev/video0
# (all three real, none sim: — configs/unit-jetson.yaml is a complete hardware config).
# With sim: endpoints `swarmloc unit` simulates this unit's devices in the scenario's world.
unit: S1
swarm: lab
transport: {kind: mqtt, host: 127.0.0.1, port: 1883}
servo: {endpoint: "sim:", id: 1, zero_step: 2037}
lidar:
  endpoint: "sim:"
  rate_hz: 20
  require_schedule: true
  model:
    k: 0.1007
    b: 2.6578
    # σ of one reading [cm] over the true distance [mm] (thesis Fig. 3.16 shape)
    sigma_cm: [[300, 4.0], [1014, 1.6], [2500, 2.2], [4062, 3.0], [5000, 2.6], [6196, 4.2], [7500, 3.6], [8634, 5.5]]
# latency_ms: written by `swarmloc camera latency --write` (the simulated camera: 5 + 25 ms)
camera: {endpoint: "sim:", width: 1920, height: 1080, exposure_ms: 10, latency_ms: 29.4}
detector: {rate_hz: 10, acquire_iterations: 3, particles: 4000}
angle_sigma_rad: [[500, 0.003], [2000, 0.002], [6000, 0.0022], [8000, 0.003]]
measure: {readings_per_target: 10, lock_frames: 3, lock_error_rad: 0.004, target_timeout_s: 30}
# Colours left out are taken from the simulated world's landmarks (sim only); on hardware
# give them as {upper: {hue: [lo, hi], saturation: [..], value: [..]}, lower: {...}}.
targets:
  - {id: S2}
  - {id: S3}
sim: {scenario: fig-3.1, seed: 1}
