#include "cli.hpp"

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace swarmloc::app {

const char* const kExitCodeTable =
    "Exit codes (the same in every command; docs/cli.md):\n"
    "  0  ok\n"
    "  1  failure: the command ran and failed (device error, bad input data, ...)\n"
    "  2  usage or config: bad command line, option value, config file or estimator plugin\n"
    "  3  device: a device could not be opened, or the MQTT broker was never reached\n"
    "  4  not found: the command ran and found nothing (detect: no landmark; dxl scan: no "
    "servo)";
const char* const kExitCodeLine =
    "Exit codes: 0 ok, 1 failure, 2 usage/config, 3 device, 4 found nothing (docs/cli.md).";

void finish_help(CLI::App& app) {
  for (CLI::Option* opt : app.get_options())
    if (opt->get_default_str() == "[]") opt->default_str("");
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string own = sub->get_footer();
    sub->footer(own.empty() ? std::string(kExitCodeLine) : own + "\n\n" + kExitCodeLine);
    finish_help(*sub);
  }
}

namespace {

// "swarmloc dxl" for the dxl subcommand: the command line that reached `app`.
std::string command_path(const CLI::App* app) {
  std::string path;
  for (; app != nullptr; app = app->get_parent())
    path = app->get_parent() ? " " + app->get_name() + path : "swarmloc" + path;
  return path;
}

}  // namespace

int exit_for_parse_error(CLI::App& root, const CLI::ParseError& e) {
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return root.exit(e);
  // The deepest subcommand the command line reached: if it needs a subcommand and got none,
  // the first word CLI11 could not place is the unknown command.
  CLI::App* app = &root;
  while (!app->get_subcommands().empty()) app = app->get_subcommands().back();
  if (app->get_require_subcommand_min() == 0 || !app->get_subcommands().empty()) {
    root.exit(e);
    return kExitUsage;
  }
  std::string unknown;
  for (const std::string& word : root.remaining(true))
    if (!word.empty() && word.front() != '-') {
      unknown = word;
      break;
    }
  std::string valid;
  for (const CLI::App* sub : app->get_subcommands([](const CLI::App* s) {
         return !s->get_group().empty();  // the hidden ones stay hidden
       }))
    valid += (valid.empty() ? "" : ", ") + sub->get_name();
  const std::string path = command_path(app);
  std::cerr << path << ": "
            << (unknown.empty() ? std::string("a command is required")
                                : "unknown command '" + unknown + "'")
            << "; the commands are: " << valid << "\nRun with --help for more information.\n";
  return kExitUsage;
}

void exit_with(int code) {
  throw CLI::RuntimeError(code);
}

void print_error(bool json, std::string_view command, std::string_view kind,
                 std::string_view message, const nlohmann::json& extra) {
  if (json) {
    nlohmann::json j{{"error", kind}, {"message", message}};
    if (extra.is_object())
      for (auto& [k, v] : extra.items()) j[k] = v;
    std::cout << j.dump() << std::endl;
  } else {
    std::cerr << "swarmloc " << command << ": " << message << std::endl;
  }
}

void print_error(bool json, std::string_view command, const hal::Error& error) {
  print_error(json, command, hal::to_string(error.kind), error.describe());
}

void print_json(const nlohmann::json& j, bool compact) {
  std::cout << (compact ? j.dump() : j.dump(2)) << std::endl;
}

long long parse_integer(std::string_view text, long long lo, long long hi, std::string_view what) {
  std::string s{text};
  std::size_t used = 0;
  long long v = 0;
  try {
    if (s.rfind("0b", 0) == 0 || s.rfind("0B", 0) == 0)
      v = std::stoll(s.substr(2), &used, 2), used += 2;
    else
      v = std::stoll(s, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size())
    throw CLI::ValidationError(std::string(what), "'" + s + "' is not an integer");
  if (v < lo || v > hi)
    throw CLI::ValidationError(std::string(what), "'" + s + "' is outside " + std::to_string(lo) +
                                                      ".." + std::to_string(hi));
  return v;
}

}  // namespace swarmloc::app
