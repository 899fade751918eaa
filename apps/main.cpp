// swarmloc: one executable, one subcommand per job (bring-up, unit runtime, base, sim, ...).
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli.hpp"

namespace swarmloc::app {
void register_all_commands(CLI::App& root);
}

int main(int argc, char** argv) {
  CLI::App root{"swarmloc " SWARMLOC_VERSION
                " - collaborative localization for swarm sensor units\n"
                "(camera + LIDAR-Lite v3 on a Dynamixel XL430 head; see README.md)"};
  root.set_version_flag("--version", SWARMLOC_VERSION);
  root.require_subcommand(1);
  root.fallthrough();
  swarmloc::app::register_all_commands(root);
  try {
    root.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    // CLI11's own codes (105 for a failed check, ...) are usage errors: exit 2.
    const int code = root.exit(e);
    return code == 0 ? swarmloc::app::kExitOk : swarmloc::app::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "swarmloc: " << e.what() << std::endl;
    return swarmloc::app::kExitFailure;
  }
  return swarmloc::app::kExitOk;
}
