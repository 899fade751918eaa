// `swarmloc dxl ARGS` run in process for the CLI tests: exit code, stdout and stderr, the
// command tree registered as the executable registers it (apps/main.cpp: one subcommand,
// fallthrough). Defined in dxl_cli_run.cpp, the one test source that compiles CLI11.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace swarmloc::test {

struct DxlRun {
  int code = 0;
  std::string out;
  std::string err;
  [[nodiscard]] nlohmann::json j() const { return nlohmann::json::parse(out); }
};

DxlRun run_dxl(std::vector<std::string> args);

}  // namespace swarmloc::test
