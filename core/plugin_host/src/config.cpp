#include "swarmloc/plugin_host/config.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "swarmloc/config/yaml_reader.hpp"

namespace swarmloc::plugin_host {

using hal::ErrorKind;
using nlohmann::json;

namespace {

json scalar_to_json(const YAML::Node& n) {
  const std::string& s = n.Scalar();
  if (n.Tag() == "!") return s;  // quoted: a string whatever it looks like
  if (s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL") return nullptr;
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  {
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 0);
    if (errno == 0 && end && *end == '\0') return v;
  }
  {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (errno == 0 && end && *end == '\0' && std::isfinite(v)) return v;
  }
  return s;
}

json to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return nullptr;
    case YAML::NodeType::Scalar:
      return scalar_to_json(n);
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& e : n) a.push_back(to_json(e));
      return a;
    }
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = to_json(kv.second);
      return o;
    }
  }
  return nullptr;
}

}  // namespace

// json::dump() throws type_error 316 on a string that is not UTF-8 (a YAML file may hold any
// bytes); an uncaught one terminated the base and the simulator (found by
// fuzz/fuzz_base_config.cpp). It is rethrown as a YAML error with the node's position, which
// every YAML reader already turns into "file:line: ..." errors.
std::string yaml_to_json(const YAML::Node& node) {
  try {
    return to_json(node).dump();
  } catch (const json::exception& e) {
    throw YAML::Exception(node.Mark(), fmt::format("params must be UTF-8 text ({})", e.what()));
  }
}

static hal::Result<EstimatorSelection> estimator_selection_throwing(const YAML::Node& root,
                                                                    std::string_view source) {
  auto bad = [&](std::string_view key, std::string_view what) {
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: {}: {}", source, key, what));
  };
  EstimatorSelection sel;
  if (!root || !root.IsMap()) {
    if (!root || root.IsNull()) return sel;
    return bad("(document)", "must be a mapping");
  }
  const YAML::Node est = root["estimator"];
  if (!est) return sel;
  if (!est.IsMap()) return bad("estimator", "must be a mapping {plugin: NAME, params: {...}}");
  for (const auto& kv : est) {
    const auto key = kv.first.as<std::string>();
    if (key != "plugin" && key != "params")
      return bad("estimator." + key, "unknown key (expected plugin, params)");
  }
  const YAML::Node plugin = est["plugin"];
  if (!plugin) return bad("estimator.plugin", "missing");
  if (!plugin.IsScalar() || plugin.Scalar().empty())
    return bad("estimator.plugin", "must be a non-empty string");
  sel.plugin = plugin.Scalar();
  if (const YAML::Node params = est["params"]; params && !params.IsNull()) {
    if (!params.IsMap()) return bad("estimator.params", "must be a mapping");
    sel.params_json = yaml_to_json(params);
  }
  return sel;
}

// yaml-cpp's as<>() throws on a non-scalar key and yaml_to_json on non-UTF-8 params: both
// become an error naming the file (and line), never an exception out of a loader.
hal::Result<EstimatorSelection> estimator_selection_from_yaml(const YAML::Node& root,
                                                              std::string_view source) {
  try {
    return estimator_selection_throwing(root, source);
  } catch (const YAML::Exception& e) {
    const std::string where =
        e.mark.is_null() ? std::string(source) : fmt::format("{}:{}", source, e.mark.line + 1);
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: estimator: {}", where, e.msg));
  }
}

hal::Result<EstimatorSelection> estimator_selection_from_yaml_file(
    const std::filesystem::path& file) {
  auto text = config::read_text_file(file);
  if (!text) return text.error().with_context(fmt::format("{}: cannot open", file.string()));
  YAML::Node root;
  try {
    root = config::load_yaml(*text, file.string());
  } catch (const config::ParseError& e) {
    return hal::make_error(ErrorKind::invalid_argument, e.message);
  } catch (const YAML::Exception& e) {
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: not valid YAML: {}", file.string(), e.what()));
  }
  return estimator_selection_from_yaml(root, file.string());
}

hal::Result<EstimatorSelection> override_selection(EstimatorSelection base,
                                                   std::optional<std::string> plugin,
                                                   std::optional<std::string> params_json) {
  if (plugin && !plugin->empty()) base.plugin = std::move(*plugin);
  if (params_json) {
    json j;
    try {
      j = json::parse(*params_json);
    } catch (const json::parse_error& e) {
      return hal::make_error(ErrorKind::invalid_argument,
                             fmt::format("--params: not valid JSON ({})", e.what()));
    }
    if (!j.is_object())
      return hal::make_error(ErrorKind::invalid_argument,
                             fmt::format("--params: must be a JSON object, got {}", j.type_name()));
    base.params_json = j.dump();
  }
  return base;
}

}  // namespace swarmloc::plugin_host
