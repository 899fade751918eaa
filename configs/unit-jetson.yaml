# Sensor unit S1 on its Jetson with the real devices (thesis §3.2): XL430-W250 on the U2D2,
# LIDAR-Lite v3 on the Jetson's I2C bus with POWER_EN on a GPIO line, See3CAM_130 over UVC.
#   swarmloc unit --config configs/unit-jetson.yaml
# Check the devices first: `swarmloc devices`, `swarmloc camera formats --device /dev/video0`,
# `swarmloc dxl --port /dev/swarmloc/dxl --baud 1000000 ping 1`. docs/runtime.md, "Real hardware".
unit: S1
swarm: lab
transport: {kind: mqtt, host: 192.168.1.10, port: 1883}   # the base station's broker
# /dev/swarmloc/dxl: the udev rule (udev/70-swarmloc.rules) names the U2D2 and sets its FTDI
# latency timer to 1 ms; latency_ms=1 here sets it too when sysfs is writable, and tells the
# bus to budget it in every reply window.
servo: {endpoint: "serial:/dev/swarmloc/dxl?baud=1000000&latency_ms=1", id: 1}
lidar:
  endpoint: "i2c:/dev/i2c-1"        # on a desk: "mcp2221:" (the only MCP2221) or "mcp2221:<serial>"
  rate_hz: 20
  require_schedule: true
  # POWER_EN (internal pull-up: released = on); the driver power-cycles a locked-up unit.
  # Which line: `gpioinfo`; it must not be claimed by another consumer.
  power_en: {chip: gpiochip0, line: 79, active_low: false}
# Exposure and white balance are locked at start (colour model of the detector); an unplugged
# camera is reopened once a second without restarting the unit. Before the first run, with a
# landmark in view: `swarmloc camera latency --config unit-jetson.yaml --write` adds
# camera.latency_ms (uvcvideo's stamp is an exposure plus the camera's latency late).
camera: {endpoint: "v4l2:/dev/video0", width: 1920, height: 1080, exposure_ms: 10}
detector: {rate_hz: 10, acquire_iterations: 3, particles: 4000}
# LiDAR model, σ tables and zero step: the thesis's Sensor 1 (configs/sensors/thesis-S1.yaml).
# A unit of your own: its own characterization file here (same keys, docs/runtime.md), or
# lidar.model from `swarmloc lidar characterize` plus angle_sigma_rad.
characterization: thesis-S1
measure: {readings_per_target: 10, lock_frames: 3, lock_error_rad: 0.004, target_timeout_s: 30}
# On hardware the colours must be given: hue/saturation/value ranges of the landmark's two
# bands as the detector sees them under the locked exposure (docs/bringup-camera.md).
targets:
  - {id: S2, upper: {hue: [84, 96]}, lower: {hue: [149, 161]}, radius_mm: 53}
  - {id: S3, upper: {hue: [20, 30]}, lower: {hue: [149, 161]}, radius_mm: 53}
