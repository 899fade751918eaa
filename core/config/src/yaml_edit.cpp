#include "swarmloc/config/yaml_edit.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <fstream>

#include "swarmloc/config/yaml_reader.hpp"

namespace swarmloc::config {

namespace {

using hal::ErrorKind;

bool blank(char c) {
  return c == ' ' || c == '\t' || c == '\r';
}

// One past the scalar that starts at `pos`: a quoted one to its closing quote, a plain one to
// the end of the line, a comment (" #") or, inside a flow map, the next ',', '}' or ']'.
std::size_t scalar_end(std::string_view t, std::size_t pos, bool flow) {
  if (pos < t.size() && (t[pos] == '"' || t[pos] == '\'')) {
    const char q = t[pos];
    for (std::size_t i = pos + 1; i < t.size(); ++i) {
      if (q == '"' && t[i] == '\\') {
        ++i;
      } else if (t[i] == q) {
        if (q == '\'' && i + 1 < t.size() && t[i + 1] == '\'') {
          ++i;  // '' is an escaped quote
          continue;
        }
        return i + 1;
      }
    }
    return t.size();
  }
  std::size_t i = pos;
  while (i < t.size() && t[i] != '\n' && !(flow && (t[i] == ',' || t[i] == '}' || t[i] == ']')) &&
         !(t[i] == '#' && i > pos && blank(t[i - 1])))
    ++i;
  while (i > pos && blank(t[i - 1])) --i;
  return i;
}

// The '}' closing the flow map whose '{' is at `open` (quotes and nested brackets skipped).
std::size_t flow_close(std::string_view t, std::size_t open) {
  int depth = 0;
  for (std::size_t i = open; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '"' || c == '\'') {
      i = scalar_end(t, i, true) - 1;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      if (--depth == 0) return i;
    }
  }
  return std::string_view::npos;
}

// One past the end of the last line holding an entry of the block map whose keys start at
// column `column` from line `first_line` on: the entries end at the first later line indented
// less (comment and blank lines in between belong to what follows).
std::size_t block_end(std::string_view t, int first_line, int column) {
  std::size_t pos = 0;
  for (int l = 0; l < first_line && pos != std::string_view::npos; ++l) {
    pos = t.find('\n', pos);
    if (pos != std::string_view::npos) ++pos;
  }
  std::size_t end = t.find('\n', pos);
  if (end == std::string_view::npos) return t.size();
  for (std::size_t line = end + 1; line < t.size();) {
    std::size_t next = t.find('\n', line);
    if (next == std::string_view::npos) next = t.size();
    const std::string_view l = t.substr(line, next - line);
    const auto ind = l.find_first_not_of(" \t\r");
    if (ind != std::string_view::npos && l[ind] != '#') {
      if (static_cast<int>(ind) < column) break;
      end = next;
    }
    line = next + 1;
  }
  return end;
}

hal::Error cannot(const Reader& r, const YAML::Node& n, std::string_view path,
                  std::string_view why) {
  return hal::make_error(ErrorKind::unsupported, r.message(n, path, why));
}

// The edit as (offset, length to replace, replacement) in `text`.
struct Splice {
  std::size_t at = 0, length = 0;
  std::string with;
};

hal::Result<Splice> splice_for(std::string_view text, const Reader& r, const YAML::Node& root,
                               std::string_view section, std::string_view key,
                               std::string_view value) {
  const std::string path = fmt::format("{}.{}", section, key);
  const std::string entry = fmt::format("{}: {}", key, value);
  const YAML::Node sec = root[std::string(section)];
  if (!sec) {
    const bool newline = text.empty() || text.back() == '\n';
    return Splice{text.size(), 0,
                  fmt::format("{}{}:\n  {}\n", newline ? "" : "\n", section, entry)};
  }
  if (!sec.IsMap())
    return cannot(r, sec, section, fmt::format("not a map: add '{}' under it by hand", entry));
  const bool flow = sec.Style() == YAML::EmitterStyle::Flow;
  if (const YAML::Node v = sec[std::string(key)]) {
    if (!v.IsScalar() && !v.IsNull())
      return cannot(r, v, path,
                    fmt::format("is a list or a map, not a value: set '{}' by hand", entry));
    const auto pos = static_cast<std::size_t>(v.Mark().pos);
    if (v.IsNull() || pos >= text.size()) {
      // "key:" with nothing after it: the value goes right after the key's colon.
      const YAML::Node k = [&] {
        for (const auto& kv : sec)
          if (kv.first.Scalar() == key) return kv.first;
        return YAML::Node();
      }();
      const auto colon = text.find(':', static_cast<std::size_t>(k.Mark().pos) + key.size());
      if (colon == std::string_view::npos) return cannot(r, k, path, "no ':' after the key");
      return Splice{colon + 1, 0, fmt::format(" {}", value)};
    }
    return Splice{pos, scalar_end(text, pos, flow) - pos, std::string(value)};
  }
  if (flow) {
    const auto open = static_cast<std::size_t>(sec.Mark().pos);
    const auto close = flow_close(text, open);
    if (close == std::string_view::npos) return cannot(r, sec, section, "no closing '}'");
    std::size_t last = close;
    while (last > open + 1 && (blank(text[last - 1]) || text[last - 1] == '\n')) --last;
    const bool first = sec.size() == 0 || text[last - 1] == ',';
    return Splice{last, 0, fmt::format("{}{}", first ? (sec.size() == 0 ? "" : " ") : ", ", entry)};
  }
  const int column = sec.Mark().column;
  const std::size_t end = block_end(text, sec.Mark().line, column);
  const std::string line = std::string(static_cast<std::size_t>(column), ' ') + entry;
  if (end >= text.size()) return Splice{text.size(), 0, "\n" + line + "\n"};
  return Splice{end + 1, 0, line + "\n"};
}

}  // namespace

hal::Result<std::string> set_scalar(std::string_view text, const std::string& file,
                                    std::string_view section, std::string_view key,
                                    std::string_view value) {
  const Reader r(file);
  std::string out(text);
  try {
    const YAML::Node root = YAML::Load(out);
    if (!root.IsMap() && !root.IsNull())
      return cannot(r, root, "(top level)", "expected a map of keys");
    SWARMLOC_TRY_ASSIGN(const Splice s, splice_for(text, r, root, section, key, value));
    out.replace(s.at, s.length, s.with);
    // The edit is read back: the key has the value and nothing else of the file broke.
    const YAML::Node again = YAML::Load(out);
    const YAML::Node v = again[std::string(section)][std::string(key)];
    if (!v.IsScalar() || v.Scalar() != value)
      return hal::make_error(ErrorKind::unsupported,
                             fmt::format("{}: {}.{}: the file's layout defeats the in-place edit; "
                                         "set '{}: {}' by hand",
                                         file, section, key, key, value));
  } catch (const YAML::Exception& e) {
    const std::string where = e.mark.is_null() ? file : fmt::format("{}:{}", file, e.mark.line + 1);
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: YAML: {} (the file is left as it was)", where, e.msg));
  }
  return out;
}

hal::Status set_scalars_in_file(const std::string& path, const std::vector<ScalarEdit>& edits,
                                const std::function<hal::Status(const std::string&)>& check) {
  auto text = read_text_file(path);
  if (!text) return text.error().with_context(fmt::format("cannot read '{}'", path));
  for (const auto& e : edits) {
    SWARMLOC_TRY_ASSIGN(auto edited, set_scalar(*text, path, e.section, e.key, e.value));
    text = std::move(edited);
  }
  if (check) SWARMLOC_TRY(check(*text));
  std::ofstream out(path, std::ios::trunc);
  out << *text;
  out.close();
  if (!out) return hal::errno_error(fmt::format("cannot write '{}'", path), errno);
  return {};
}

}  // namespace swarmloc::config
