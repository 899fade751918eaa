// Estimator plugins: a shared library libswarmloc_estimator_<name>.so exporting the data
// symbol swarmloc_estimator_info and the function swarmloc_estimator_api() (estimator_abi.h),
// found by name in
//   1. each directory of $SWARMLOC_PLUGIN_PATH (colon-separated), in order,
//   2. the build tree's plugin directory (SWARMLOC_PLUGIN_BUILD_DIR),
//   3. the install directory (SWARMLOC_PLUGIN_INSTALL_DIR, <libdir>/swarmloc/plugins),
// or given as a path (anything containing '/'). The ABI version, the info size and the name
// (which must be the file's <name>) are read from the file and checked before it is dlopen'ed,
// so a mismatching plugin runs no code at all, static initialisers included. The function
// table (version, size, name, no NULL function) is checked after swarmloc_estimator_api()
// returns and before any function in it is called. The library stays loaded while any
// Estimator made from it exists (each Estimator holds a shared reference to its PluginLibrary).
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/estimator_abi.h"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::plugin_host {

// "libswarmloc_estimator_<name>.so"
[[nodiscard]] std::string plugin_file_name(std::string_view name);

// The search path described above, from the environment at the time of the call.
[[nodiscard]] std::vector<std::filesystem::path> default_plugin_dirs();

class PluginLibrary {
 public:
  ~PluginLibrary();
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] const swl_estimator_api& api() const { return *api_; }
  // The table's optional smoothed(), NULL when the plugin has none or its table predates it.
  using SmoothedFn = decltype(swl_estimator_api::smoothed);
  [[nodiscard]] SmoothedFn smoothed() const {
    return api_->struct_size >= offsetof(swl_estimator_api, smoothed) + sizeof(SmoothedFn)
               ? api_->smoothed
               : nullptr;
  }
  [[nodiscard]] std::string_view name() const { return api_->name; }
  [[nodiscard]] std::string_view description() const {
    return api_->description ? api_->description : "";
  }

  // Opens one file: check its info, dlopen, find the entry point, check the table. Errors name
  // the path.
  [[nodiscard]] static hal::Result<std::shared_ptr<const PluginLibrary>> open(
      const std::filesystem::path& file);

 private:
  PluginLibrary(std::filesystem::path path, void* handle, const swl_estimator_api* api)
      : path_(std::move(path)), handle_(handle), api_(api) {}
  std::filesystem::path path_;
  void* handle_;
  const swl_estimator_api* api_;
};

// Finds and opens a plugin by name (or path). A name that is not found lists every file it
// tried; a found file that fails to load is reported with its path and reason (and the search
// stops there: a broken plugin earlier in the path is not silently shadowed by a later one).
[[nodiscard]] hal::Result<std::shared_ptr<const PluginLibrary>> load_plugin(
    std::string_view name_or_path,
    const std::vector<std::filesystem::path>& dirs = default_plugin_dirs());

// One estimator instance of a plugin. Move-only; destroys the instance before releasing its
// reference on the library.
class Estimator {
 public:
  // params_json: a JSON object ("{}" when empty). A failing create() reports the plugin's
  // last_error with the library path.
  [[nodiscard]] static hal::Result<Estimator> create(std::shared_ptr<const PluginLibrary> library,
                                                     std::string_view params_json = "{}");
  // load_plugin + create.
  [[nodiscard]] static hal::Result<Estimator> open(
      std::string_view name_or_path, std::string_view params_json = "{}",
      const std::vector<std::filesystem::path>& dirs = default_plugin_dirs());

  Estimator(Estimator&& other) noexcept;
  Estimator& operator=(Estimator&& other) noexcept;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;
  ~Estimator();

  // Validates the problem, hands it to the plugin, checks and converts its answer.
  [[nodiscard]] hal::Result<estimation::Solution> solve(const estimation::Problem& problem);
  // Whether the plugin answers smoothed().
  [[nodiscard]] bool has_smoothed() const { return library_->smoothed() != nullptr; }
  // The plugin's estimate at a past time t_s from everything it has taken in (a smoother's
  // non-causal answer), for the units and landmarks of `problem` (the last one solved).
  // Errors: unsupported when the plugin has no smoothed(); its failure, as solve's.
  [[nodiscard]] hal::Result<estimation::Solution> smoothed(const estimation::Problem& problem,
                                                           double t_s);

  [[nodiscard]] std::string_view name() const { return library_->name(); }
  [[nodiscard]] const PluginLibrary& library() const { return *library_; }

 private:
  Estimator(std::shared_ptr<const PluginLibrary> library, swl_estimator* instance)
      : library_(std::move(library)), instance_(instance) {}
  void reset() noexcept;
  template <class Call>
  hal::Result<estimation::Solution> call_plugin(const estimation::Problem& problem,
                                                const char* what, Call&& call);
  std::shared_ptr<const PluginLibrary> library_;
  swl_estimator* instance_ = nullptr;
};

}  // namespace swarmloc::plugin_host
