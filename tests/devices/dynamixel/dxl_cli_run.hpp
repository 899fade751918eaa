// `swarmloc dxl ARGS` run in process for the CLI tests: exit code, stdout and stderr, the
// command tree registered as the executable registers it (apps/main.cpp: one subcommand,
// fallthrough).
#pragma once

#include <CLI/CLI.hpp>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace swarmloc::app {
void register_dxl(CLI::App& root);
}

namespace swarmloc::test {

struct DxlRun {
  int code = 0;
  std::string out;
  std::string err;
  [[nodiscard]] nlohmann::json j() const { return nlohmann::json::parse(out); }
};

inline DxlRun run_dxl(std::vector<std::string> args) {
  args.insert(args.begin(), "swarmloc");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  CLI::App root;
  root.require_subcommand(1);
  root.fallthrough();
  swarmloc::app::register_dxl(root);
  std::ostringstream out, err;
  auto* old_out = std::cout.rdbuf(out.rdbuf());
  auto* old_err = std::cerr.rdbuf(err.rdbuf());
  DxlRun r;
  try {
    root.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::RuntimeError& e) {
    r.code = e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    r.code = root.exit(e, out, err);
  }
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

}  // namespace swarmloc::test
