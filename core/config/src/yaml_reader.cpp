#include "swarmloc/config/yaml_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

namespace swarmloc::config {

namespace {

std::string join(std::string_view path, std::string_view key) {
  return path.empty() ? std::string(key) : fmt::format("{}.{}", path, key);
}

// "a.b[2].c" -> the node it names in `root`, or the nearest present node on the way; `found`:
// the whole path was there. (Node handles are rebound with reset(): operator= would write
// one node's content over another's.)
YAML::Node nearest(const YAML::Node& root, std::string_view path, bool& found) {
  YAML::Node at;
  at.reset(root);
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '.') {
      ++i;
      continue;
    }
    const YAML::Node& here = at;
    YAML::Node next;
    if (path[i] == '[') {
      const auto close = path.find(']', i);
      if (close == std::string_view::npos || !here.IsSequence()) break;
      const std::string digits(path.substr(i + 1, close - i - 1));
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) break;
      const auto index = std::stoul(digits);
      if (index >= here.size()) break;
      next.reset(here[index]);
      i = close + 1;
    } else {
      const auto end = path.find_first_of(".[", i);
      const std::string key(
          path.substr(i, end == std::string_view::npos ? path.size() - i : end - i));
      if (!here.IsMap() || !here[key]) break;
      next.reset(here[key]);
      i = end == std::string_view::npos ? path.size() : end;
    }
    at.reset(next);
  }
  found = i >= path.size();
  return at;
}

bool is_key_path(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '[' ||
           c == ']';
  });
}

std::string fmt_number(double v) {
  return fmt::format("{}", v);
}

}  // namespace

hal::Result<std::string> read_text_file(const std::filesystem::path& file, std::size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO with no writer must not hang; it is refused below.
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return hal::errno_error("", errno);  // the caller says what it opened
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return hal::errno_error("", errno);
  if (!S_ISREG(st.st_mode))
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        S_ISDIR(st.st_mode) ? "a directory, not a file" : "not a regular file (a device or FIFO)");
  const auto too_big = [&](std::uint64_t n) {
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        fmt::format("{} bytes, more than the {} KiB such a file may have", n, max_bytes >> 10));
  };
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes)
    return too_big(static_cast<std::uint64_t>(st.st_size));
  // Read to the end, whatever st_size said (procfs files say 0), stopping past the limit.
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return hal::errno_error("read failed", errno);
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > max_bytes) return too_big(text.size());
  }
  return text;
}

namespace {

// Walks the parser's events only, building nothing: the first alias stops it.
class AliasFinder final : public YAML::EventHandler {
 public:
  std::optional<YAML::Mark> alias;
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    if (!alias) alias = mark;
  }
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace

YAML::Node load_yaml(std::string_view text, const std::string& file) {
  {
    std::istringstream in{std::string(text)};
    YAML::Parser parser(in);
    AliasFinder finder;
    // The first document only, as YAML::Load reads: yaml-cpp's HandleNextDocument can report
    // one more document for ever on some malformed input after a "---" (found by fuzzing).
    parser.HandleNextDocument(finder);
    if (finder.alias)
      throw ParseError{
          fmt::format("{}:{}: YAML aliases (*name) are not accepted: write the value "
                      "out (an alias can multiply a small file into gigabytes)",
                      file, finder.alias->line + 1)};
  }
  return YAML::Load(std::string(text));
}

bool Range::contains(double v) const {
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::str() const {
  const bool no_lo = std::isinf(lo), no_hi = std::isinf(hi);
  if (no_lo && no_hi) return "finite";
  if (no_hi) return fmt::format("{} {}", lo_open ? ">" : ">=", fmt_number(lo));
  if (no_lo) return fmt::format("{} {}", hi_open ? "<" : "<=", fmt_number(hi));
  return fmt::format("in {}{}, {}{}", lo_open ? "(" : "[", fmt_number(lo), fmt_number(hi),
                     hi_open ? ")" : "]");
}

std::string list_names(std::initializer_list<std::string_view> names) {
  std::string s;
  for (auto n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

std::string Reader::where(const YAML::Node& n, std::string_view path) const {
  const int line = n.IsDefined() && n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
  const std::string_view p = path.empty() ? std::string_view("(top level)") : path;
  return line > 0 ? fmt::format("{}:{}: {}", file_, line, p) : fmt::format("{}: {}", file_, p);
}

std::string Reader::message(const YAML::Node& n, std::string_view path,
                            std::string_view why) const {
  return fmt::format("{}: {}", where(n, path), why);
}

void Reader::fail(const YAML::Node& n, std::string_view path, std::string_view why) const {
  throw ParseError{message(n, path, why)};
}

void Reader::keys(const YAML::Node& n, std::string_view path,
                  std::initializer_list<std::string_view> allowed) const {
  if (!n.IsMap()) fail(n, path, "expected a map");
  for (const auto& kv : n) {
    if (!kv.first.IsScalar())
      fail(kv.first, path, "a key must be a plain word, not a list or a map");
    const auto k = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      // A misspelt key is named; anything else (a password file, /etc/shadow given as a
      // config) is not quoted back: the error may end up in a log.
      if (k.size() <= 64 && is_key_path(k))
        fail(kv.first, join(path, k), fmt::format("unknown key (known: {})", list_names(allowed)));
      fail(kv.first, path.empty() ? "(top level)" : path,
           fmt::format("a key that is not a name ({} characters, not shown): is this the file "
                       "you meant? (known keys: {})",
                       k.size(), list_names(allowed)));
    }
  }
}

double Reader::number(const YAML::Node& n, std::string_view path, Range range) const {
  if (!n.IsDefined()) fail(n, path, "missing");
  if (!n.IsScalar()) fail(n, path, "expected a number");
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(n, path, fmt::format("expected a number, got '{}'", n.Scalar()));
  }
  if (!std::isfinite(v)) fail(n, path, "must be finite");
  if (!range.contains(v))
    fail(n, path, fmt::format("must be {}, got {}", range.str(), fmt_number(v)));
  return v;
}

long long Reader::integer(const YAML::Node& n, std::string_view path, long long lo,
                          long long hi) const {
  if (!n.IsDefined()) fail(n, path, "missing");
  const auto bad = [&] { fail(n, path, fmt::format("expected an integer in [{}, {}]", lo, hi)); };
  if (!n.IsScalar()) bad();
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    // "3.0" is the integer 3; "3.5", "x" and out-of-range values are not integers.
    double d = 0;
    try {
      d = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, path, fmt::format("expected an integer in [{}, {}], got '{}'", lo, hi, n.Scalar()));
    }
    if (!(d == std::floor(d) && d >= -9e18 && d <= 9e18)) bad();
    v = static_cast<long long>(d);
  }
  if (v < lo || v > hi) bad();
  return v;
}

std::uint64_t Reader::unsigned_integer(const YAML::Node& n, std::string_view path) const {
  if (!n.IsDefined()) fail(n, path, "missing");
  if (n.IsScalar() && !n.Scalar().empty() && n.Scalar()[0] != '-') {
    try {
      return n.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
    }
  }
  fail(n, path, "expected an integer >= 0");
}

std::string Reader::text(const YAML::Node& n, std::string_view path) const {
  if (!n.IsDefined()) fail(n, path, "missing");
  if (!n.IsScalar()) fail(n, path, "expected a string");
  return n.Scalar();
}

bool Reader::boolean(const YAML::Node& n, std::string_view path) const {
  if (!n.IsDefined()) fail(n, path, "missing");
  try {
    if (n.IsScalar()) return n.as<bool>();
  } catch (const YAML::Exception&) {
  }
  fail(n, path,
       n.IsScalar() ? fmt::format("expected true or false, got '{}'", n.Scalar())
                    : "expected true or false");
}

std::vector<double> Reader::numbers(const YAML::Node& n, std::string_view path, std::size_t count,
                                    std::string_view shape) const {
  if (!n.IsDefined()) fail(n, path, "missing");
  if (!n.IsSequence() || (count && n.size() != count))
    fail(n, path, fmt::format("expected {}", shape));
  std::vector<double> v;
  for (std::size_t i = 0; i < n.size(); ++i)
    v.push_back(number(n[i], fmt::format("{}[{}]", path, i)));
  return v;
}

hal::Error Reader::locate(const YAML::Node& root, hal::Error e) const {
  const std::string prefix = file_ + ": ";
  if (e.message.rfind(prefix, 0) != 0) return e;
  const auto end = e.message.find(": ", prefix.size());
  if (end == std::string::npos) return e;
  const std::string_view key =
      std::string_view(e.message).substr(prefix.size(), end - prefix.size());
  if (!is_key_path(key)) return e;
  bool found = false;
  const YAML::Node n = nearest(root, key, found);
  // A top-level key that is absent has no line of its own: the document's first says nothing.
  if (!n.IsDefined() || n.Mark().line < 0 || (!found && n.is(root))) return e;
  e.message = fmt::format("{}:{}: {}", file_, n.Mark().line + 1, e.message.substr(prefix.size()));
  return e;
}

Section::Section(const Reader& reader, const YAML::Node& node, std::string path,
                 std::initializer_list<std::string_view> allowed)
    : reader_(reader), node_(node), path_(std::move(path)) {
  if (present()) reader_.keys(node_, path_, allowed);
}

bool Section::has(std::string_view key) const {
  if (!present()) return false;
  const YAML::Node& n = node_;
  return static_cast<bool>(n[std::string(key)]);
}

YAML::Node Section::at(std::string_view key) const {
  if (!present()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& n = node_;
  const YAML::Node v =
      n[std::string(key)];  // absent: yaml-cpp's invalid node, whose IsMap() throws
  return v.IsDefined() ? v : YAML::Node(YAML::NodeType::Undefined);
}

std::string Section::path(std::string_view key) const {
  return join(path_, key);
}

void Section::fail(std::string_view key, std::string_view why) const {
  const YAML::Node n = at(key);
  // An absent key is blamed on its section's line; the document's first line says nothing.
  if (!n.IsDefined() && path_.empty())
    reader_.fail(YAML::Node(YAML::NodeType::Undefined), path(key), why);
  reader_.fail(n.IsDefined() ? n : node_, path(key), why);
}

Section Section::section(std::string_view key,
                         std::initializer_list<std::string_view> allowed) const {
  return Section(reader_, at(key), path(key), allowed);
}

void Section::get(std::string_view key, std::string& out) const {
  if (has(key)) out = reader_.text(at(key), path(key));
}

void Section::get(std::string_view key, bool& out) const {
  if (has(key)) out = reader_.boolean(at(key), path(key));
}

void Section::get(std::string_view key, double& out, Range range) const {
  if (has(key)) out = reader_.number(at(key), path(key), range);
}

void Section::get(std::string_view key, std::optional<double>& out, Range range) const {
  if (has(key)) out = reader_.number(at(key), path(key), range);
}

void Section::require(std::string_view key, std::string_view hint) const {
  if (!has(key))
    fail(key, hint.empty() ? std::string("missing") : fmt::format("missing ({})", hint));
}

std::string Section::text(std::string_view key, std::string_view hint) const {
  require(key, hint);
  return reader_.text(at(key), path(key));
}

double Section::number(std::string_view key, Range range, std::string_view hint) const {
  require(key, hint);
  return reader_.number(at(key), path(key), range);
}

}  // namespace swarmloc::config
