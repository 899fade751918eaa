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
    fmt::print(stderr, "[{}] {}: {}\n", to_string(l), printable(who), printable(line));
  };
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto b = static_cast<unsigned char>(c);
    if (b >= 0x20 && b != 0x7f) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else {
      out += fmt::format("\\x{:02x}", b);
    }
  }
  return out;
}

LogSink null_sink() {
  return [](LogLevel, std::string_view, std::string_view) {};
}

}  // namespace swarmloc::log
