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
                "(camera + LIDAR-Lite v3 on a Dynamixel XL430 head; see README.md)",
                "swarmloc"};  // "Usage: swarmloc ...", not the path the binary was run by
  root.set_version_flag("--version", SWARMLOC_VERSION);
  root.require_subcommand(1);
  root.fallthrough();
  // Every option's default in --help, for options added after this line (all of them).
  root.option_defaults()->always_capture_default();
  swarmloc::app::register_all_commands(root);
  swarmloc::app::finish_help(root);
  root.footer(swarmloc::app::kExitCodeTable);
  try {
    root.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    return swarmloc::app::exit_for_parse_error(root, e);
  } catch (const std::exception& e) {
    std::cerr << "swarmloc: " << e.what() << std::endl;
    return swarmloc::app::kExitFailure;
  }
  return swarmloc::app::kExitOk;
}
