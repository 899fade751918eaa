// A piecewise-linear table y(x): the thesis interpolates σ linearly between characterized
// distances (§3.4.2.1 for range, §3.4.2.2 for angle). Outside the table the end values hold.
// In the HAL so that the device twins (which sit below core) and the sensor models of core
// share one type: a model is handed down as is, never converted point by point.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

class InterpolatedTable {
 public:
  struct Point {
    double x = 0;
    double y = 0;
    friend bool operator==(const Point&, const Point&) = default;
  };

  // A one-point table (a constant).
  explicit InterpolatedTable(double constant = 0.0) : points_{{0.0, constant}} {}
  // Points must be finite with strictly increasing x (they are not re-sorted: an unsorted
  // table is a data error worth reporting). `what` names the table in errors.
  static Result<InterpolatedTable> create(std::vector<Point> points,
                                          std::string_view what = "table");

  [[nodiscard]] double at(double x) const;
  [[nodiscard]] std::span<const Point> points() const { return points_; }
  [[nodiscard]] double min_x() const { return points_.front().x; }
  [[nodiscard]] double max_x() const { return points_.back().x; }
  friend bool operator==(const InterpolatedTable&, const InterpolatedTable&) = default;

 private:
  explicit InterpolatedTable(std::vector<Point> p) : points_(std::move(p)) {}
  std::vector<Point> points_;
};

}  // namespace swarmloc::hal
