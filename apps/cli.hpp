// Shared helpers for the thin `swarmloc` subcommands: exit codes and error output.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::app {

// Exit codes shared by every subcommand: the same error gets the same code in every command.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,  // the operation failed (device error, a file whose contents are bad)
  // Bad command line or config (CLI11's own parse errors map here too): an option value, a
  // config or input file named that is missing or unreadable, an --out that cannot be written,
  // an estimator plugin that cannot be found, loaded or given its params.
  kExitUsage = 2,
  kExitNoDevice = 3,  // a device could not be opened, or the MQTT broker was never reached
  kExitNotFound = 4,  // the command ran and found nothing: no landmark (detect), no servo (scan)
};

// The exit-code table for `swarmloc --help` (docs/cli.md has the same table) and the one-line
// form every subcommand's --help ends with.
extern const char* const kExitCodeTable;
extern const char* const kExitCodeLine;

// Ends every help text under `app` (its subcommands' too) with kExitCodeLine, an existing footer
// kept above it; an empty list is not shown as a default ("ID... INT=[]").
void finish_help(CLI::App& app);

// The exit code for a CLI11 parse error, after printing it: 0 for --help/--version, else
// kExitUsage. A missing or unknown subcommand says so and lists the valid ones.
int exit_for_parse_error(CLI::App& root, const CLI::ParseError& e);

// Ends the subcommand with `code` (caught in main; CLI11 prints nothing for it).
[[noreturn]] void exit_with(int code);

// Prints an error the way every subcommand does: with --json one object
// {"error": kind, "message": ...} on stdout, else "swarmloc <cmd>: message" on stderr.
void print_error(bool json, std::string_view command, std::string_view kind,
                 std::string_view message, const nlohmann::json& extra = nullptr);
void print_error(bool json, std::string_view command, const hal::Error& error);

// Pretty JSON for --json output (one object per line when `compact`), numbers spelled as
// docs/cli.md "JSON conventions" says (jsonfmt: integers stay integers, no float noise).
void print_json(const nlohmann::json& j, bool compact = false);
// The same text without printing it (for a line written with other output).
std::string json_text(const nlohmann::json& j, bool compact = true);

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
