// Typed reads from a YAML tree whose every error names the file, the line and the key path
// ("<file>:<line>: <path>: why"); shared by the scenario and faults loaders (private header).
// A failure is thrown as ParseError and turned into a hal::Error at each loader's entry point.
#pragma once

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace swarmloc::sim::detail {

struct ParseError {
  std::string message;
};

struct YamlReader {
  std::string file;

  [[noreturn]] void fail(const YAML::Node& n, const std::string& path, const std::string& why) const {
    const int line = n.IsDefined() && n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
    throw ParseError{line > 0 ? fmt::format("{}:{}: {}: {}", file, line, path, why)
                              : fmt::format("{}: {}: {}", file, path, why)};
  }
  void keys(const YAML::Node& n, const std::string& path, std::initializer_list<std::string_view> allowed) const {
    if (!n.IsMap()) fail(n, path, "expected a map");
    for (const auto& kv : n) {
      const auto k = kv.first.as<std::string>();
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(kv.first, path.empty() ? k : path + "." + k, fmt::format("unknown key (known: {})", list));
      }
    }
  }
  double number(const YAML::Node& n, const std::string& path) const {
    if (!n.IsDefined()) fail(n, path, "missing");
    if (!n.IsScalar()) fail(n, path, "expected a number");
    try {
      const double v = n.as<double>();
      if (!std::isfinite(v)) fail(n, path, "must be finite");
      return v;
    } catch (const YAML::Exception&) {
      fail(n, path, fmt::format("expected a number, got '{}'", n.Scalar()));
    }
  }
  double number_or(const YAML::Node& parent, const std::string& key, const std::string& path, double fallback) const {
    const YAML::Node n = parent[key];
    return n.IsDefined() ? number(n, path + "." + key) : fallback;
  }
  double positive(const YAML::Node& parent, const std::string& key, const std::string& path, double fallback) const {
    const double v = number_or(parent, key, path, fallback);
    if (!(v > 0)) fail(parent[key], path + "." + key, fmt::format("must be > 0, got {}", v));
    return v;
  }
  int integer(const YAML::Node& n, const std::string& path, int lo, int hi) const {
    const double v = number(n, path);
    if (v != std::floor(v) || v < lo || v > hi) fail(n, path, fmt::format("expected an integer in [{}, {}]", lo, hi));
    return static_cast<int>(v);
  }
  std::string text(const YAML::Node& n, const std::string& path) const {
    if (!n.IsDefined()) fail(n, path, "missing");
    if (!n.IsScalar()) fail(n, path, "expected a string");
    return n.Scalar();
  }
  bool boolean(const YAML::Node& n, const std::string& path) const {
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(n, path, "expected true or false");
    }
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& path, std::size_t count, const char* shape) const {
    if (!n.IsDefined()) fail(n, path, "missing");
    if (!n.IsSequence() || (count && n.size() != count)) fail(n, path, fmt::format("expected {}", shape));
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(number(n[i], fmt::format("{}[{}]", path, i)));
    return v;
  }
};

}  // namespace swarmloc::sim::detail
