#include "model_sections.hpp"

#include <string>
#include <vector>

namespace swarmloc::sensing {

InterpolatedTable read_table(const config::Section& s, std::string_view key,
                             std::string_view shape) {
  const config::Reader& r = s.reader();
  s.require(key);
  const YAML::Node t = s.at(key);
  const std::string path = s.path(key);
  if (!t.IsSequence() || t.size() == 0)
    r.fail(t, path, "expected a non-empty list of " + std::string(shape));
  std::vector<InterpolatedTable::Point> pts;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::string at = path + "[" + std::to_string(i) + "]";
    if (!t[i].IsSequence() || t[i].size() != 2) r.fail(t[i], at, "expected " + std::string(shape));
    pts.push_back(
        {r.number(t[i][0], at + "[0]"), r.number(t[i][1], at + "[1]", config::Range::above(0))});
  }
  auto table = InterpolatedTable::create(std::move(pts), r.where(t, path));
  if (!table) throw config::ParseError{table.error().message};
  return std::move(*table);
}

}  // namespace swarmloc::sensing
