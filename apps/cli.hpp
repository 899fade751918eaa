// Shared helpers for the thin `swarmloc` subcommands: help text, parse errors and option checks
// (CLI11); the exit codes and error and JSON output are in output.hpp, included here.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <string_view>

#include "output.hpp"

namespace swarmloc::app {

// Ends every help text under `app` (its subcommands' too) with kExitCodeLine, an existing footer
// kept above it; an empty list is not shown as a default ("ID... INT=[]").
void finish_help(CLI::App& app);

// The exit code for a CLI11 parse error, after printing it: 0 for --help/--version, else
// kExitUsage. A missing or unknown subcommand says so and lists the valid ones.
int exit_for_parse_error(CLI::App& root, const CLI::ParseError& e);

// Parses "0x62", "98", "0b1100010" into an integer in [lo, hi]; throws CLI::ValidationError.
long long parse_integer(std::string_view text, long long lo, long long hi, std::string_view what);

// Option checks whose messages print their bounds the way a person writes them (CLI11's
// NonNegativeNumber prints DBL_MAX in 309 digits, its Range prints 0.5 as 0.500000), and say
// what the value is: `unit` ("s", "mm", ...) follows the bounds when not empty.
CLI::Validator non_negative(std::string_view unit = "");
CLI::Validator in_range(double lo, double hi, std::string_view unit = "");
// A whole number in [lo, hi] ("0x10" too): 1e23 and 2.5 are refused with the reason, not
// converted into an integer option.
CLI::Validator whole_number(long long lo, long long hi);
inline constexpr long long kMaxSeed = 9'223'372'036'854'775'807LL;  // every --seed: 0..2^63 − 1

}  // namespace swarmloc::app
