// The runtime's names for the log seam (core/log): UnitRuntime takes a runtime::LogSink, and
// the apps and the harness that build one spell it so.
#pragma once

#include "swarmloc/log/log.hpp"

namespace swarmloc::runtime {

using log::LogLevel;
using log::LogSink;
using log::null_sink;
using log::stderr_sink;
using log::to_string;

}  // namespace swarmloc::runtime
