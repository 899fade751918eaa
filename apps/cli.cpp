#include "cli.hpp"

#include <fmt/format.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/jsonfmt/jsonfmt.hpp"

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
    std::cout << jsonfmt::dump(std::move(j)) << std::endl;
  } else {
    std::cerr << "swarmloc " << command << ": " << message << std::endl;
  }
}

void print_error(bool json, std::string_view command, const hal::Error& error) {
  print_error(json, command, hal::to_string(error.kind), error.describe());
}

void print_json(const nlohmann::json& j, bool compact) {
  std::cout << json_text(j, compact) << std::endl;
}

std::string json_text(const nlohmann::json& j, bool compact) {
  return jsonfmt::dump(j, compact ? -1 : 2);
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

namespace {

// The number in `text`, or nullopt (with nothing else after it).
std::optional<double> as_number(const std::string& text) {
  std::size_t used = 0;
  try {
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::string with_unit(double v, std::string_view unit) {
  return unit.empty() ? fmt::format("{:g}", v) : fmt::format("{:g} {}", v, unit);
}

}  // namespace

CLI::Validator non_negative(std::string_view unit) {
  const std::string u{unit};
  return CLI::Validator(
      [u](std::string& text) -> std::string {
        const auto v = as_number(text);
        if (!v) return "'" + text + "' is not a number";
        if (*v < 0.0) return fmt::format("{} is negative; must be >= {}", text, with_unit(0, u));
        return {};
      },
      u.empty() ? "NUMBER >= 0" : "NUMBER >= 0 (" + u + ")");
}

CLI::Validator in_range(double lo, double hi, std::string_view unit) {
  const std::string u{unit};
  return CLI::Validator(
      [lo, hi, u](std::string& text) -> std::string {
        const auto v = as_number(text);
        if (!v) return "'" + text + "' is not a number";
        if (*v < lo || *v > hi)
          return fmt::format("{} is outside {}..{}", text, with_unit(lo, ""), with_unit(hi, u));
        return {};
      },
      fmt::format("NUMBER in {}..{}", with_unit(lo, ""), with_unit(hi, u)));
}

CLI::Validator whole_number(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        try {
          parse_integer(text, lo, hi, "");
        } catch (const CLI::ValidationError&) {
          const auto v = as_number(text);
          if (v && *v == std::floor(*v) &&
              (*v < static_cast<double>(lo) || *v > static_cast<double>(hi)))
            return fmt::format("{} is outside {}..{}", text, lo, hi);
          if (v) return fmt::format("{} is not a whole number in {}..{}", text, lo, hi);
          return fmt::format("'{}' is not a whole number", text);
        }
        return {};
      },
      fmt::format("INT in {}..{}", lo, hi));
}

void check_out_dir(std::string_view cmd, bool json_out, const std::string& out) {
  if (out.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  std::string why;
  if (ec)
    why = "cannot create the directory: " + ec.message();
  else if (!std::filesystem::is_directory(out, ec))
    why = "not a directory";
  else if (::access(out.c_str(), W_OK | X_OK) != 0)
    why = "the directory is not writable";
  if (why.empty()) return;
  print_error(json_out, cmd, "io", fmt::format("--out {}: {}", out, why));
  exit_with(kExitUsage);
}

}  // namespace swarmloc::app
