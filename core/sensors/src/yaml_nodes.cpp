#include "yaml_nodes.hpp"

#include <cerrno>
#include <fstream>
#include <sstream>

namespace swarmloc::sensors {

hal::Result<YAML::Node> parse_yaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           source + ": not valid YAML: " + e.what());
  }
}

hal::Result<std::string> read_text_file(const std::filesystem::path& path,
                                        const std::string& what) {
  std::ifstream in(path);
  if (!in) return hal::errno_error("cannot open " + what + " '" + path.string() + "'", errno);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace swarmloc::sensors
