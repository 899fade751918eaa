// What every `swarmloc` subcommand prints and exits with: the exit codes, error output and
// JSON output. Apart from cli.hpp (the CLI11 parts) so that code which only reports, not
// parses (the unit checklist, the broker watch), does not compile CLI11's header-only parser.
#pragma once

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

// Ends the subcommand with `code` (caught in main; CLI11 prints nothing for it).
[[noreturn]] void exit_with(int code);

// Prints an error the way every subcommand does: with --json one object
// {"error": kind, "message": ...} on stdout, else "swarmloc <cmd>: message" on stderr.
void print_error(bool json, std::string_view command, std::string_view kind,
                 std::string_view message, const nlohmann::json& extra = nullptr);
void print_error(bool json, std::string_view command, const hal::Error& error);

// --out DIR must be a directory a report can go into, checked before a long run so that a typo
// in the path loses nothing: created if missing, else exit 2 naming the option and the reason.
void check_out_dir(std::string_view command, bool json, const std::string& out);

// Pretty JSON for --json output (one object per line when `compact`), numbers spelled as
// docs/cli.md "JSON conventions" says (jsonfmt: integers stay integers, no float noise).
void print_json(const nlohmann::json& j, bool compact = false);
// The same text without printing it (for a line written with other output).
std::string json_text(const nlohmann::json& j, bool compact = true);

}  // namespace swarmloc::app
