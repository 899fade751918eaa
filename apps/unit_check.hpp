// `swarmloc unit --check --config unit.yaml`: the bring-up checklist of one unit. It validates
// the config, opens every device (real or simulated, as the endpoints say), pings the servo and
// reads its model number, probes the LiDAR and takes one reading, grabs one camera frame,
// reaches the broker and looks at the schedule and time-sync settings; it never starts the
// runtime loop. One line per item, ok or FAIL, and for each failure what to do
// (docs/runtime.md "Checking a unit").
#pragma once

#include <string>

namespace swarmloc::app {

// Prints the checklist (JSON with `json`) and returns the exit code: 0 all passed, 2 the
// config is invalid (kExitUsage), 3 a device or the broker failed (kExitNoDevice), 1 anything
// else (the system clock not synchronized for time.source: system).
int run_unit_check(const std::string& config_path, bool json);

}  // namespace swarmloc::app
