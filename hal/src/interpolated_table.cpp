#include "swarmloc/hal/interpolated_table.hpp"

#include <algorithm>
#include <cmath>

namespace swarmloc::hal {

Result<InterpolatedTable> InterpolatedTable::create(std::vector<Point> points,
                                                    std::string_view what) {
  if (points.empty())
    return make_error(ErrorKind::invalid_argument, std::string(what) + ": no points");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y))
      return make_error(ErrorKind::invalid_argument,
                        std::string(what) + ": point " + std::to_string(i) + " is not finite");
    if (i > 0 && !(points[i].x > points[i - 1].x))
      return make_error(ErrorKind::invalid_argument,
                        std::string(what) + ": x must increase strictly (point " +
                            std::to_string(i) + " at " + std::to_string(points[i].x) + " follows " +
                            std::to_string(points[i - 1].x) + ")");
  }
  return InterpolatedTable(std::move(points));
}

double InterpolatedTable::at(double x) const {
  if (x <= points_.front().x) return points_.front().y;
  if (x >= points_.back().x) return points_.back().y;
  auto hi = std::upper_bound(points_.begin(), points_.end(), x,
                             [](double v, const Point& p) { return v < p.x; });
  auto lo = hi - 1;
  const double f = (x - lo->x) / (hi->x - lo->x);
  return lo->y + f * (hi->y - lo->y);
}

}  // namespace swarmloc::hal
