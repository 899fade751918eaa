// A tiny log seam for the unit runtime and the base station (each transition logged).
// Lines go to a sink the caller chooses: stderr for `swarmloc unit|base`, a silent or
// collecting sink for `swarmloc sim` and the tests. No global logger.
#pragma once

#include <functional>
#include <string>
#include <string_view>

namespace swarmloc::log {

enum class LogLevel : unsigned char { debug, info, warn, error };
std::string_view to_string(LogLevel l) noexcept;

using LogSink = std::function<void(LogLevel, std::string_view who, std::string_view line)>;

// "[info] S1: configure -> active" on stderr, for levels >= `min`.
LogSink stderr_sink(LogLevel min = LogLevel::info);
// Drops everything.
LogSink null_sink();

// `text` with every control character (bytes 0x00-0x1f and 0x7f: newlines, carriage returns,
// terminal escape sequences) written as \n, \r, \t or \xNN, so a field taken from a network
// payload cannot forge log lines or drive the operator's terminal. stderr_sink applies it.
std::string printable(std::string_view text);

}  // namespace swarmloc::log
