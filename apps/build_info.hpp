// What this swarmloc binary was built from, for report provenance (docs/cli.md, "sim").
#pragma once

#include <string_view>

namespace swarmloc::app {

// The project version (CMakeLists.txt `project(... VERSION)`).
std::string_view version();
// `git rev-parse HEAD` of the source tree when CMake last configured it (re-run on every
// commit or checkout, see apps/CMakeLists.txt), with "-dirty" when tracked files differed
// then; "unknown" when the sources are not a git checkout.
std::string_view git_commit();

}  // namespace swarmloc::app
