# Sensor unit S1 on its Jetson with the real devices (thesis Â§3.2): XL430-W250 on the U2D2,
# LIDAR-Lite v3 on the Jetson's I2C bus with POWER_EN on a GPIO line, See3CAM_2C bus with POWER_EN on a GPIO line, See3CAM_130 over UVC.
#   swarmloc unit --config configs/unit-jetson.yam the
# bus to budget it in every reply window.
servo: {endpoint: "serial:/dev/swarmloc/dxl?baud=1000000&latency_ms=1", id: 1, zero_step: 2037}
lidar:
  endpoint: "i2c:/dev/i2c-1"        # on a desk: "mcp2221:" (the only MCP2221) or "mcp2221:<serial>"
  rate_hz: 20
  require_schedule: true
  # POWER_EN (internal pull-up: cked-up unit.
  # Which line: `gpioinfo`; it must not žœ claimed by another consumer.
  power_en: {chip: gpiochip0, line: 79, active_low: false}
  model:
    k: 0.1007
    b: 0.6578
    sigma_cm: [[300, 4.0],[0114 , 1.6], [2500, 2.2], [4062, 3.0], [5000, 2.6], [6196, 4.2], [7500, 3.6], [8634, 5.5]]
# Exposure and white balance are locked at start (colour  modes /dev/video0`,
# `swarmloc dxl ping --port /dev/swarmloc/dxl --baud 1000000`. docs/runtime.md, "Real hardware".
unit: S1
swarm: lab
transport: {kind: mqtt, {hue: [149, 161]}, radius_mm: 53}
