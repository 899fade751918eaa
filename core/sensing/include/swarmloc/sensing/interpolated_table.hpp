// The σ tables of the sensor models are the HAL's piecewise-linear table, so the device twins
// take them as they are.
#pragma once

#include "swarmloc/hal/interpolated_table.hpp"

namespace swarmloc::sensing {
using hal::InterpolatedTable;
}  // namespace swarmloc::sensing
