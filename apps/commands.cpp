// The subcommands of `swarmloc`, one per apps/cmd_<name>.cpp (each defines
// `void register_<name>(CLI::App&)`). A new subcommand is one line here and one source in
// apps/CMakeLists.txt; the order below is the order of `swarmloc --help`.
#include <CLI/CLI.hpp>

namespace swarmloc::app {

void register_accuracy(CLI::App& root);
void register_base(CLI::App& root);
void register_calibrate(CLI::App& root);
void register_camera(CLI::App& root);
void register_detect(CLI::App& root);
void register_devices(CLI::App& root);
void register_dxl(CLI::App& root);
void register_dxl_sim(CLI::App& root);
void register_estimate(CLI::App& root);
void register_lidar(CLI::App& root);
void register_replay(CLI::App& root);
void register_sim(CLI::App& root);
void register_unit(CLI::App& root);

void register_all_commands(CLI::App& root) {
  for (auto* reg :
       {register_accuracy, register_base, register_calibrate, register_camera, register_detect,
        register_devices, register_dxl, register_dxl_sim, register_estimate, register_lidar,
        register_replay, register_sim, register_unit})
    reg(root);
}

}  // namespace swarmloc::app
