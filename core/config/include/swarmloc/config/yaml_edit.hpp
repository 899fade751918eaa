// Writes one calibrated value into a config file as the operator wrote it: the value of
// `section.key` is replaced where it stands (or the key added to the end of `section`), and
// every other byte (comments, blank lines, key order, flow or block style, quoting) is kept.
// This is how `swarmloc camera calibrate-centre --write` and `camera latency --write` put their
// results into unit.yaml, so a second --write updates the value instead of adding another.
//
//   camera: {endpoint: "v4l2:/dev/video0", width: 1920}   # flow: ", key: value" before '}'
//   camera:                                                # block: a line "  key: value"
//     endpoint: "v4l2:/dev/video0"                         # after the section's last entry
//
// The positions come from yaml-cpp's node marks (line, column, offset of each key and value);
// the text is only scanned from a mark to the end of the scalar there. A section that is not a
// map and a value that is itself a list or a map are refused (edit those by hand), and the
// edited text is parsed again: the result is never a file that means something else.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::config {

// `text` with top-level `section`'s `key` set to `value` (YAML scalar text as it is to appear,
// e.g. "1003.5"); `file` names the document in errors. A missing section is appended as a
// block map at the end of the file.
[[nodiscard]] hal::Result<std::string> set_scalar(std::string_view text, const std::string& file,
                                                  std::string_view section, std::string_view key,
                                                  std::string_view value);

// set_scalar on a file: read, edit, write back (the whole file is written only once every
// edit succeeded). `check` may refuse the edited text before it is written (e.g. by parsing
// it with the loader that will read it).
struct ScalarEdit {
  std::string section, key, value;
};
[[nodiscard]] hal::Status set_scalars_in_file(
    const std::string& path, const std::vector<ScalarEdit>& edits,
    const std::function<hal::Status(const std::string&)>& check = {});

}  // namespace swarmloc::config
