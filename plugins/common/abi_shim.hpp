// The C face every in-tree estimator plugin shares (estimator_abi.h): the info symbol, the
// function table, the entry point and the exception barrier, written once. A plugin supplies
// its instance type and an Impl:
//
//   struct swl_estimator { Options options; std::string last_error; };  // last_error required
//   struct JointImpl {
//     static constexpr const char* error_prefix = "joint: ";  // before every last_error text
//     // The instance, or nullptr with `error` set (bad params).
//     static std::unique_ptr<swl_estimator> create(const char* params_json, std::string& error);
//     // false with `error` set on failure. problem and out are checked non-NULL before.
//     static bool solve(swl_estimator& e, const swl_problem& problem, swl_solution& out,
//                       std::string& error);
//   };
//   SWARMLOC_ESTIMATOR_PLUGIN(JointImpl, "joint", "what it does");
//
// An Impl that also defines
//     static bool smoothed(swl_estimator& e, double t, const swl_problem& problem,
//                          swl_solution& out, std::string& error);
// gets the table's optional smoothed() (its estimate at a past time t); the others leave it NULL.
//
// No exception leaves a plugin function: each one catches everything and reports it through
// last_error (docs/plugins.md).
#pragma once

#include <cstdint>
#include <exception>
#include <memory>
#include <string>

#include "swarmloc/estimator_abi.h"

namespace swarmloc::plugin_shim {

// Estimator is swl_estimator; a template parameter so that the plugin's definition of it need
// only come before the SWARMLOC_ESTIMATOR_PLUGIN line, not before this header.
template <class Impl, class Estimator = swl_estimator>
struct AbiShim {
  // The reason of the last failed create() on this thread: last_error(NULL).
  static std::string& create_error() {
    thread_local std::string error;
    return error;
  }

  static Estimator* create(const char* params_json) noexcept {
    try {
      std::string error;
      auto estimator = Impl::create(params_json, error);
      create_error() = estimator ? std::string() : Impl::error_prefix + error;
      return estimator.release();
    } catch (const std::exception& ex) {
      create_error() = Impl::error_prefix + std::string(ex.what());
    } catch (...) {
      create_error() = Impl::error_prefix + std::string("unknown exception");
    }
    return nullptr;
  }

  // The barrier of solve() and smoothed(): arguments checked, last_error set on failure, no
  // exception out. `call(error)` runs the Impl's function.
  template <class Call>
  static int32_t guarded(Estimator* e, const char* what, const swl_problem* problem,
                         swl_solution* out, Call&& call) noexcept {
    if (e == nullptr) return 1;
    try {
      e->last_error.clear();
      if (problem == nullptr || out == nullptr || (problem->unit_count > 0 && !out->units) ||
          (problem->landmark_count > 0 && !out->landmarks)) {
        e->last_error = Impl::error_prefix + std::string(what) + ": NULL problem or output arrays";
        return 1;
      }
      std::string error;
      if (call(error)) return 0;
      e->last_error = Impl::error_prefix + error;
    } catch (const std::exception& ex) {
      e->last_error = Impl::error_prefix + std::string(ex.what());
    } catch (...) {
      e->last_error = Impl::error_prefix + std::string("unknown exception");
    }
    return 1;
  }

  static int32_t solve(Estimator* e, const swl_problem* problem, swl_solution* out) noexcept {
    return guarded(e, "solve", problem, out,
                   [&](std::string& error) { return Impl::solve(*e, *problem, *out, error); });
  }

  static int32_t smoothed(Estimator* e, double t, const swl_problem* problem,
                          swl_solution* out) noexcept {
    return guarded(e, "smoothed", problem, out, [&](std::string& error) {
      return Impl::smoothed(*e, t, *problem, *out, error);
    });
  }

  // The table's entry: smoothed() when Impl defines it, else NULL.
  static constexpr auto smoothed_entry() {
    using Fn = int32_t (*)(Estimator*, double, const swl_problem*, swl_solution*);
    if constexpr (requires { &Impl::smoothed; })
      return Fn{&smoothed};
    else
      return Fn{nullptr};
  }

  static const char* last_error(const Estimator* e) noexcept {
    return e == nullptr ? create_error().c_str() : e->last_error.c_str();
  }

  static void destroy(Estimator* e) noexcept { delete e; }
};

}  // namespace swarmloc::plugin_shim

// The exported swarmloc_estimator_info, the function table and swarmloc_estimator_api(), for
// a plugin whose file is libswarmloc_estimator_<name_literal>.so. Use once, at file scope.
#define SWARMLOC_ESTIMATOR_PLUGIN(Impl, name_literal, description_literal)                     \
  SWARMLOC_ESTIMATOR_DEFINE_INFO(name_literal);                                                \
  namespace {                                                                                  \
  const swl_estimator_api swarmloc_plugin_api_ = {                                             \
      SWARMLOC_ESTIMATOR_ABI_VERSION,                                                          \
      sizeof(swl_estimator_api),                                                               \
      name_literal,                                                                            \
      description_literal,                                                                     \
      &::swarmloc::plugin_shim::AbiShim<Impl>::create,                                         \
      &::swarmloc::plugin_shim::AbiShim<Impl>::solve,                                          \
      &::swarmloc::plugin_shim::AbiShim<Impl>::last_error,                                     \
      &::swarmloc::plugin_shim::AbiShim<Impl>::destroy,                                        \
      ::swarmloc::plugin_shim::AbiShim<Impl>::smoothed_entry(),                                \
  };                                                                                           \
  }                                                                                            \
  extern "C" SWARMLOC_ESTIMATOR_EXPORT const swl_estimator_api* swarmloc_estimator_api(void) { \
    return &swarmloc_plugin_api_;                                                              \
  }
