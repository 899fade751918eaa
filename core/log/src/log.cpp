#include "swarmloc/log/log.hpp"

#include <fmt/format.h>

#include <cstdio>

namespace swarmloc::log {

std::string_view to_string(LogLevel l) noexcept {
  switch (l) {
    case LogLevel::debug:
      return "debug";
    case LogLevel::info:
      return "info";
    case LogLevel::warn:
      return "warn";
    case LogLevel::error:
      return "error";
  }
  return "?";
}

LogSink stderr_sink(LogLevel min) {
  return [min](LogLevel l, std::string_view who, std::string_view line) {
    if (l < min) return;
    fmt::print(stderr, "[{}] {}: {}\n", to_string(l), who, line);
  };
}

LogSink null_sink() {
  return [](LogLevel, std::string_view, std::string_view) {};
}

}  // namespace swarmloc::log
