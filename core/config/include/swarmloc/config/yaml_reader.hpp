// The one YAML reader of every config file (unit.yaml, base.yaml, scenarios, fault lists).
// Every error names the file, the line and the key path, says what is wrong and what is
// allowed: "unit.yaml:7: lidar.rate_hz: must be in (0, 500], got 900".
//
// Parsers are written straight-line: a Reader or Section call that finds a mistake throws
// ParseError, and parse_document (the only entry point) turns it, and anything yaml-cpp
// throws, into an invalid_argument error. No exception leaves parse_document.
//
// Checks that need the whole config (ranges of a struct's validate(), cross-key rules) name
// their key as "<file>: <key>: why"; Reader::locate adds the line of that key in the document,
// so a config built in code and a parsed file are checked by the same validate().
#pragma once

#include <yaml-cpp/yaml.h>

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::config {

struct ParseError {
  std::string message;
};

// An interval a number must lie in; str() is how errors say it: "[0.1, 1000)", ">= 0", "> 0".
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  static Range at_least(double lo) { return {lo}; }
  static Range above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true}; }
  static Range closed(double lo, double hi) { return {lo, hi}; }
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
  static Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
  [[nodiscard]] bool contains(double v) const;
  [[nodiscard]] std::string str() const;
};

// One spelling of an enum value: the table a config key is read with and printed from.
template <class E>
struct Name {
  std::string_view name;
  E value;
};

// Joins the names of a table for "what is allowed": "in_process, mqtt".
std::string list_names(std::initializer_list<std::string_view> names);

template <class E, std::size_t N>
std::string_view name_of(const Name<E> (&table)[N], E value) {
  for (const auto& n : table)
    if (n.value == value) return n.name;
  return "?";
}

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[nodiscard]] const std::string& file() const { return file_; }

  // "<file>:<line>: <path>" (no line for a node that is not in the document).
  [[nodiscard]] std::string where(const YAML::Node& n, std::string_view path) const;
  // "<file>:<line>: <path>: <why>".
  [[nodiscard]] std::string message(const YAML::Node& n, std::string_view path,
                                    std::string_view why) const;
  [[noreturn]] void fail(const YAML::Node& n, std::string_view path, std::string_view why) const;

  // `n` must be a map whose keys are all in `allowed`.
  void keys(const YAML::Node& n, std::string_view path,
            std::initializer_list<std::string_view> allowed) const;

  // Typed reads of a node that must be there ("missing" otherwise).
  [[nodiscard]] double number(const YAML::Node& n, std::string_view path, Range range = {}) const;
  [[nodiscard]] long long integer(const YAML::Node& n, std::string_view path, long long lo,
                                  long long hi) const;
  [[nodiscard]] std::uint64_t unsigned_integer(const YAML::Node& n, std::string_view path) const;
  [[nodiscard]] std::string text(const YAML::Node& n, std::string_view path) const;
  [[nodiscard]] bool boolean(const YAML::Node& n, std::string_view path) const;
  // A list of `count` numbers (any length when 0); `shape` says what is expected.
  [[nodiscard]] std::vector<double> numbers(const YAML::Node& n, std::string_view path,
                                            std::size_t count, std::string_view shape) const;
  template <class E, std::size_t N>
  [[nodiscard]] E choice(const YAML::Node& n, std::string_view path,
                         const Name<E> (&table)[N]) const {
    const std::string s = text(n, path);
    std::string names;
    for (const auto& t : table) {
      if (t.name == s) return t.value;
      names += (names.empty() ? "" : ", ") + std::string(t.name);
    }
    fail(n, path, "'" + s + "' unknown (" + names + ")");
  }

  // A validator's error "<file>: <key>: why" as "<file>:<line>: <key>: why", the line being
  // that of the key in `root` (of its nearest present parent); any other error unchanged.
  [[nodiscard]] hal::Error locate(const YAML::Node& root, hal::Error e) const;

 private:
  std::string file_;
};

// A map at a key path. Getters leave `out` as it is where the key is absent, so a struct's
// defaults stay the single place defaults are written.
class Section {
 public:
  // An undefined `node` is an absent section: every getter finds nothing.
  Section(const Reader& reader, const YAML::Node& node, std::string path,
          std::initializer_list<std::string_view> allowed);

  [[nodiscard]] bool present() const { return node_.IsDefined() && !node_.IsNull(); }
  [[nodiscard]] bool has(std::string_view key) const;
  [[nodiscard]] YAML::Node at(std::string_view key) const;  // undefined where absent
  [[nodiscard]] std::string path(std::string_view key) const;
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const YAML::Node& node() const { return node_; }
  [[nodiscard]] const Reader& reader() const { return reader_; }
  [[noreturn]] void fail(std::string_view key, std::string_view why) const;

  [[nodiscard]] Section section(std::string_view key,
                                std::initializer_list<std::string_view> allowed) const;

  void get(std::string_view key, std::string& out) const;
  void get(std::string_view key, bool& out) const;
  void get(std::string_view key, double& out, Range range = {}) const;
  void get(std::string_view key, std::optional<double>& out, Range range = {}) const;
  template <std::integral T>
  requires(!std::same_as<T, bool>) void get(std::string_view key, T& out,
                                            long long lo = lowest<T>(),
                                            long long hi = highest<T>()) const {
    if (!has(key)) return;
    if constexpr (std::same_as<T, std::uint64_t>)
      out = reader_.unsigned_integer(at(key), path(key));
    else
      out = static_cast<T>(reader_.integer(at(key), path(key), lo, hi));
  }
  template <class E, std::size_t N>
  void get(std::string_view key, E& out, const Name<E> (&table)[N]) const {
    if (has(key)) out = reader_.choice(at(key), path(key), table);
  }

  // Required keys: "missing (<hint>)" when absent.
  [[nodiscard]] std::string text(std::string_view key, std::string_view hint = {}) const;
  [[nodiscard]] double number(std::string_view key, Range range = {},
                              std::string_view hint = {}) const;
  void require(std::string_view key, std::string_view hint = {}) const;

 private:
  template <class T>
  static constexpr long long lowest() {
    return static_cast<long long>(std::numeric_limits<T>::lowest());
  }
  template <class T>
  static constexpr long long highest() {
    return std::numeric_limits<T>::max() >
                   static_cast<unsigned long long>(std::numeric_limits<long long>::max())
               ? std::numeric_limits<long long>::max()
               : static_cast<long long>(std::numeric_limits<T>::max());
  }
  const Reader& reader_;
  YAML::Node node_;
  std::string path_;
};

// The largest config, scenario, fault list or characterization file read (the shipped ones are
// under 3 KB): a bigger file, or /dev/zero, is refused before it is read, not after it has
// filled the memory.
inline constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;

// The whole file, if it is a regular file (not a device, FIFO or directory) of at most
// `max_bytes`. The error says why in a few words, never quoting the file; each loader puts
// what the file is in front of it.
[[nodiscard]] hal::Result<std::string> read_text_file(const std::filesystem::path& file,
                                                      std::size_t max_bytes = kMaxConfigBytes);

// `text` as one YAML document. Aliases (`*name`) are refused, ParseError naming the file and
// the line: no config needs them, and nine nested aliases make a 400-byte file gigabytes
// (an "alias bomb") once anything walks the tree. yaml-cpp's own exceptions pass through.
[[nodiscard]] YAML::Node load_yaml(std::string_view text, const std::string& file);

// Loads `text` as one YAML document named `file` in errors, checks its top level is a map
// and runs `parse(reader, root)`. A ParseError, and any exception of yaml-cpp (a mapping used
// as a key, bad syntax), becomes an invalid_argument error naming the file and the line.
template <class T, class F>
hal::Result<T> parse_document(std::string_view text, const std::string& file, F&& parse) {
  const Reader reader(file);
  try {
    const YAML::Node root = load_yaml(text, file);
    if (!root.IsMap()) reader.fail(root, "(top level)", "expected a map of keys");
    return parse(reader, root);
  } catch (const ParseError& e) {
    return hal::make_error(hal::ErrorKind::invalid_argument, e.message);
  } catch (const YAML::Exception& e) {
    const std::string where =
        e.mark.is_null() ? file : file + ":" + std::to_string(e.mark.line + 1);
    return hal::make_error(hal::ErrorKind::invalid_argument, where + ": YAML: " + e.msg);
  }
}

}  // namespace swarmloc::config
