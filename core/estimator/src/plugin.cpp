// The only file of core/ that includes <dlfcn.h> (POSIX dynamic loading).
#include "swarmloc/estimator/plugin.hpp"

#include <dlfcn.h>
#include <fmt/format.h>

#include <cstdlib>
#include <system_error>

#include "swarmloc/estimation/validate.hpp"
#include "swarmloc/estimator/abi_convert.hpp"

#ifndef SWARMLOC_PLUGIN_BUILD_DIR
#error "SWARMLOC_PLUGIN_BUILD_DIR must be defined by the build"
#endif
#ifndef SWARMLOC_PLUGIN_INSTALL_DIR
#error "SWARMLOC_PLUGIN_INSTALL_DIR must be defined by the build"
#endif

namespace swarmloc::estimator {

namespace fs = std::filesystem;
using hal::ErrorKind;

std::string plugin_file_name(std::string_view name) {
  return fmt::format("libswarmloc_estimator_{}.so", name);
}

std::vector<fs::path> default_plugin_dirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("SWARMLOC_PLUGIN_PATH"); env && *env) {
    std::string_view rest{env};
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      const auto part = rest.substr(0, colon);
      if (!part.empty()) dirs.emplace_back(part);
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
  dirs.emplace_back(SWARMLOC_PLUGIN_BUILD_DIR);
  dirs.emplace_back(SWARMLOC_PLUGIN_INSTALL_DIR);
  return dirs;
}

PluginLibrary::~PluginLibrary() {
  if (handle_) dlclose(handle_);
}

hal::Result<std::shared_ptr<const PluginLibrary>> PluginLibrary::open(const fs::path& file) {
  const std::string where = file.string();
  // RTLD_LOCAL: two plugins may both link swarmloc_geometry statically without their symbols
  // resolving to each other. RTLD_NOW: an unresolved symbol fails here, not mid-solve.
  void* handle = dlopen(where.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    return hal::make_error(ErrorKind::io, fmt::format("cannot load estimator plugin {}: {}", where,
                                                      why ? why : "dlopen failed"));
  }
  auto fail = [&](ErrorKind kind, std::string why) -> hal::Error {
    dlclose(handle);
    return hal::make_error(kind, fmt::format("estimator plugin {}: {}", where, why));
  };
  dlerror();
  void* sym = dlsym(handle, SWARMLOC_ESTIMATOR_ENTRY_POINT);
  if (!sym) {
    const char* why = dlerror();
    return fail(ErrorKind::not_found,
                fmt::format("no entry point {}() ({})", SWARMLOC_ESTIMATOR_ENTRY_POINT,
                            why ? why : "symbol is NULL"));
  }
  // POSIX guarantees a data pointer from dlsym converts to a function pointer; C++ needs the
  // conditionally-supported cast spelled out.
  auto entry = reinterpret_cast<swl_estimator_entry_fn>(sym);
  const swl_estimator_api* api = entry();
  if (!api) return fail(ErrorKind::protocol, "entry point returned NULL");
  if (api->abi_version != SWARMLOC_ESTIMATOR_ABI_VERSION)
    return fail(ErrorKind::unsupported,
                fmt::format("ABI version {} (this swarmloc speaks version {})", api->abi_version,
                            SWARMLOC_ESTIMATOR_ABI_VERSION));
  // A larger table is a newer minor revision with appended fields: still usable.
  if (api->struct_size < sizeof(swl_estimator_api))
    return fail(ErrorKind::unsupported,
                fmt::format("function table of {} bytes, expected at least {}", api->struct_size,
                            sizeof(swl_estimator_api)));
  if (!api->name || !*api->name) return fail(ErrorKind::protocol, "no name in the function table");
  if (!api->create || !api->solve || !api->last_error || !api->destroy)
    return fail(ErrorKind::protocol, "a NULL function in the function table");
  return std::shared_ptr<const PluginLibrary>(new PluginLibrary(file, handle, api));
}

hal::Result<std::shared_ptr<const PluginLibrary>> load_plugin(std::string_view name_or_path,
                                                              const std::vector<fs::path>& dirs) {
  if (name_or_path.empty())
    return hal::make_error(ErrorKind::invalid_argument, "estimator plugin name is empty");
  if (name_or_path.find('/') != std::string_view::npos) {
    const fs::path file{name_or_path};
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
      return hal::make_error(ErrorKind::not_found,
                             fmt::format("estimator plugin file {} does not exist", file.string()));
    return PluginLibrary::open(file);
  }
  for (char c : name_or_path) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok)
      return hal::make_error(ErrorKind::invalid_argument,
                             fmt::format("estimator plugin name '{}' has a character other than "
                                         "letters, digits, '_' and '-'", name_or_path));
  }
  const std::string file_name = plugin_file_name(name_or_path);
  std::string tried;
  for (const auto& dir : dirs) {
    const fs::path candidate = dir / file_name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return PluginLibrary::open(candidate);
    tried += fmt::format("{}{}", tried.empty() ? "" : ", ", dir.string());
  }
  return hal::make_error(ErrorKind::not_found,
                         fmt::format("estimator plugin '{}' not found: no {} in {} (set "
                                     "SWARMLOC_PLUGIN_PATH to add directories)",
                                     name_or_path, file_name, tried.empty() ? "(no directories)" : tried));
}

hal::Result<Estimator> Estimator::create(std::shared_ptr<const PluginLibrary> library,
                                         std::string_view params_json) {
  const std::string params{params_json.empty() ? std::string_view{"{}"} : params_json};
  swl_estimator* instance = library->api().create(params.c_str());
  if (!instance) {
    const char* why = library->api().last_error(nullptr);
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("estimator plugin {}: create failed: {}",
                                       library->path().string(),
                                       why && *why ? why : "(no reason given)"));
  }
  return Estimator(std::move(library), instance);
}

hal::Result<Estimator> Estimator::open(std::string_view name_or_path, std::string_view params_json,
                                       const std::vector<fs::path>& dirs) {
  auto lib = load_plugin(name_or_path, dirs);
  if (!lib) return std::move(lib).error();
  return create(std::move(*lib), params_json);
}

Estimator::Estimator(Estimator&& other) noexcept
    : library_(std::move(other.library_)), instance_(other.instance_) {
  other.instance_ = nullptr;
}

Estimator& Estimator::operator=(Estimator&& other) noexcept {
  if (this != &other) {
    reset();
    library_ = std::move(other.library_);
    instance_ = other.instance_;
    other.instance_ = nullptr;
  }
  return *this;
}

Estimator::~Estimator() { reset(); }

void Estimator::reset() noexcept {
  // The instance goes first: its code lives in the library the shared_ptr may unload.
  if (instance_ && library_) library_->api().destroy(instance_);
  instance_ = nullptr;
  library_.reset();
}

hal::Result<estimation::Solution> Estimator::solve(const estimation::Problem& problem) {
  SWARMLOC_TRY(estimation::validate(problem));
  AbiProblem in(problem);
  AbiSolution out(problem.units.size(), problem.landmarks.size());
  const auto& api = library_->api();
  if (api.solve(instance_, in.get(), out.get()) != 0) {
    const char* why = api.last_error(instance_);
    return hal::make_error(ErrorKind::io,
                           fmt::format("estimator plugin {}: solve failed: {}",
                                       library_->path().string(),
                                       why && *why ? why : "(no reason given)"));
  }
  return out.to_solution(library_->path().string());
}

}  // namespace swarmloc::estimator
