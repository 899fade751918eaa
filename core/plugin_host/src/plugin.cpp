// The only file of core/ that includes <dlfcn.h> (POSIX dynamic loading).
#include "swarmloc/plugin_host/plugin.hpp"

#include <dlfcn.h>
#include <fmt/format.h>

#include <cstdlib>
#include <cstring>
#include <system_error>

#include "elf_symbol.hpp"
#include "swarmloc/estimation/validate.hpp"
#include "swarmloc/plugin_host/abi_convert.hpp"

#ifndef SWARMLOC_PLUGIN_BUILD_DIR
#error "SWARMLOC_PLUGIN_BUILD_DIR must be defined by the build"
#endif
#ifndef SWARMLOC_PLUGIN_INSTALL_DIR
#error "SWARMLOC_PLUGIN_INSTALL_DIR must be defined by the build"
#endif

namespace swarmloc::plugin_host {

namespace fs = std::filesystem;
using hal::ErrorKind;

std::string plugin_file_name(std::string_view name) {
  return fmt::format("libswarmloc_estimator_{}.so", name);
}

std::vector<fs::path> default_plugin_dirs() {
  std::vector<fs::path> dirs;
  // secure_getenv: a set-user-ID or capability-raised swarmloc (GPIO, raw sockets) must not
  // load code from a directory its unprivileged caller chose.
  if (const char* env = secure_getenv("SWARMLOC_PLUGIN_PATH"); env && *env) {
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

namespace {

constexpr std::string_view kFilePrefix = "libswarmloc_estimator_";
constexpr std::string_view kFileSuffix = ".so";

// The <name> of libswarmloc_estimator_<name>.so, or an error for any other file name.
hal::Result<std::string> name_from_file(const fs::path& file) {
  const std::string base = file.filename().string();
  if (base.size() <= kFilePrefix.size() + kFileSuffix.size() || !base.starts_with(kFilePrefix) ||
      !base.ends_with(kFileSuffix))
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("file name {} is not {}<name>{}", base, kFilePrefix, kFileSuffix));
  return base.substr(kFilePrefix.size(), base.size() - kFilePrefix.size() - kFileSuffix.size());
}

// Reads and checks swarmloc_estimator_info from the file, before anything of it is loaded.
hal::Status check_info(const fs::path& file, const std::string& expected_name) {
  auto read = read_elf_symbol(file, SWARMLOC_ESTIMATOR_INFO_SYMBOL);
  if (!read && read.error().kind == ErrorKind::not_found)  // ABI version 1 had no info symbol
    return std::move(read).error().with_context(
        fmt::format("not an ABI version {} plugin", SWARMLOC_ESTIMATOR_ABI_VERSION));
  SWARMLOC_TRY_ASSIGN(const auto bytes, std::move(read));
  // The version first: it is the one field every ABI version puts first.
  std::uint32_t version = 0;
  if (bytes.size() < sizeof version)
    return hal::make_error(ErrorKind::protocol, "plugin info symbol is too small");
  std::memcpy(&version, bytes.data(), sizeof version);
  if (version != SWARMLOC_ESTIMATOR_ABI_VERSION)
    return hal::make_error(ErrorKind::unsupported,
                           fmt::format("ABI version {} (this swarmloc speaks version {})", version,
                                       SWARMLOC_ESTIMATOR_ABI_VERSION));
  swl_estimator_info info{};
  if (bytes.size() < sizeof info)
    return hal::make_error(
        ErrorKind::unsupported,
        fmt::format("plugin info of {} bytes, expected at least {}", bytes.size(), sizeof info));
  std::memcpy(&info, bytes.data(), sizeof info);
  if (info.struct_size < sizeof info)
    return hal::make_error(ErrorKind::unsupported,
                           fmt::format("plugin info struct_size {}, expected at least {}",
                                       info.struct_size, sizeof info));
  const std::string_view name{info.name, strnlen(info.name, sizeof info.name)};
  if (name.size() == sizeof info.name)
    return hal::make_error(ErrorKind::protocol, "plugin info name is not NUL-terminated");
  if (name != expected_name)
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("the plugin calls itself '{}' but its file name says '{}' "
                                       "(rename the file or fix the plugin's name)",
                                       name, expected_name));
  return {};
}

// Checks the table swarmloc_estimator_api() returned, before any function in it is called.
hal::Status check_table(const swl_estimator_api* api, const std::string& expected_name) {
  if (!api) return hal::make_error(ErrorKind::protocol, "entry point returned NULL");
  if (api->abi_version != SWARMLOC_ESTIMATOR_ABI_VERSION)
    return hal::make_error(ErrorKind::unsupported,
                           fmt::format("function table of ABI version {} (this swarmloc speaks "
                                       "version {})",
                                       api->abi_version, SWARMLOC_ESTIMATOR_ABI_VERSION));
  // A larger table is a newer minor revision with appended fields: still usable. A smaller one
  // down to the base size lacks optional fields only (smoothed): they are read as NULL.
  if (api->struct_size < SWARMLOC_ESTIMATOR_API_BASE_SIZE)
    return hal::make_error(ErrorKind::unsupported,
                           fmt::format("function table of {} bytes, expected at least {}",
                                       api->struct_size, SWARMLOC_ESTIMATOR_API_BASE_SIZE));
  if (!api->name || api->name != expected_name)
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("function table name '{}' is not the info name '{}'",
                                       api->name ? api->name : "(NULL)", expected_name));
  if (!api->create || !api->solve || !api->last_error || !api->destroy)
    return hal::make_error(ErrorKind::protocol, "a NULL function in the function table");
  return {};
}

}  // namespace

hal::Result<std::shared_ptr<const PluginLibrary>> PluginLibrary::open(const fs::path& file) {
  const std::string where = file.string();
  const std::string context = "estimator plugin " + where;
  SWARMLOC_TRY_ASSIGN(const std::string name, name_from_file(file).with_context(context));
  SWARMLOC_TRY(check_info(file, name).with_context(context));
  // RTLD_LOCAL: two plugins may both link swarmloc_geometry statically without their symbols
  // resolving to each other. RTLD_NOW: an unresolved symbol fails here, not mid-solve.
  void* handle = dlopen(where.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    return hal::make_error(ErrorKind::io, fmt::format("cannot load estimator plugin {}: {}", where,
                                                      why ? why : "dlopen failed"));
  }
  dlerror();
  void* sym = dlsym(handle, SWARMLOC_ESTIMATOR_ENTRY_POINT);
  if (!sym) {
    // Copied before dlclose: the text dlerror() points at belongs to libdl, and the next dl
    // call (dlclose) frees it.
    const char* err = dlerror();
    const std::string why = err ? err : "symbol is NULL";
    dlclose(handle);
    return hal::make_error(
        ErrorKind::not_found,
        fmt::format("{}: no entry point {}() ({})", context, SWARMLOC_ESTIMATOR_ENTRY_POINT, why));
  }
  // POSIX guarantees a data pointer from dlsym converts to a function pointer; C++ needs the
  // conditionally-supported cast spelled out.
  auto entry = reinterpret_cast<swl_estimator_entry_fn>(sym);
  const swl_estimator_api* api = entry();
  if (auto s = check_table(api, name); !s) {
    dlclose(handle);
    return std::move(s).error().with_context(context);
  }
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
                                         "letters, digits, '_' and '-'",
                                         name_or_path));
  }
  const std::string file_name = plugin_file_name(name_or_path);
  std::string tried;
  for (const auto& dir : dirs) {
    const fs::path candidate = dir / file_name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return PluginLibrary::open(candidate);
    tried += fmt::format("{}{}", tried.empty() ? "" : ", ", dir.string());
  }
  return hal::make_error(
      ErrorKind::not_found,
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
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("estimator plugin {}: create failed: {}", library->path().string(),
                    why && *why ? why : "(no reason given)"));
  }
  return Estimator(std::move(library), instance);
}

hal::Result<Estimator> Estimator::open(std::string_view name_or_path, std::string_view params_json,
                                       const std::vector<fs::path>& dirs) {
  SWARMLOC_TRY_ASSIGN(auto lib, load_plugin(name_or_path, dirs));
  return create(std::move(lib), params_json);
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

Estimator::~Estimator() {
  reset();
}

void Estimator::reset() noexcept {
  // The instance goes first: its code lives in the library the shared_ptr may unload.
  if (instance_ && library_) library_->api().destroy(instance_);
  instance_ = nullptr;
  library_.reset();
}

// Validates the problem, converts it, runs `call` (the plugin's solve or smoothed) and converts
// and checks its answer; a failing call reports the plugin's last_error, naming `what`.
template <class Call>
hal::Result<estimation::Solution> Estimator::call_plugin(const estimation::Problem& problem,
                                                         const char* what, Call&& call) {
  SWARMLOC_TRY(estimation::validate(problem));
  AbiProblem in(problem);
  AbiSolution out(problem.units.size(), problem.landmarks.size());
  if (call(in.get(), out.get()) != 0) {
    const char* why = library_->api().last_error(instance_);
    return hal::make_error(
        ErrorKind::io, fmt::format("estimator plugin {}: {} failed: {}", library_->path().string(),
                                   what, why && *why ? why : "(no reason given)"));
  }
  return out.to_solution(library_->path().string());
}

hal::Result<estimation::Solution> Estimator::solve(const estimation::Problem& problem) {
  return call_plugin(problem, "solve", [&](const swl_problem* in, swl_solution* out) {
    return library_->api().solve(instance_, in, out);
  });
}

hal::Result<estimation::Solution> Estimator::smoothed(const estimation::Problem& problem,
                                                      double t_s) {
  const auto fn = library_->smoothed();
  if (!fn)
    return hal::make_error(
        ErrorKind::unsupported,
        fmt::format("estimator plugin {} gives no smoothed estimates", library_->path().string()));
  return call_plugin(problem, "smoothed", [&](const swl_problem* in, swl_solution* out) {
    return fn(instance_, t_s, in, out);
  });
}

}  // namespace swarmloc::plugin_host
