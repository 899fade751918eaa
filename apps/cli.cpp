#include "cli.hpp"

#include <cstdio>
#include <iostream>

#include "swarmloc/jsonfmt/jsonfmt.hpp"

namespace swarmloc::app {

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

}  // namespace swarmloc::app
