#include "dxl_cli_run.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

namespace swarmloc::app {
void register_dxl(CLI::App& root);
}

namespace swarmloc::test {

DxlRun run_dxl(std::vector<std::string> args) {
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
