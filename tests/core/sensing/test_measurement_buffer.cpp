// Thesis §3.3.1: readings are paired with an image at the image's timestamp by interpolation,
// and a failed interpolation says why instead of returning a sentinel number.
#include <catch2/catch.hpp>

#include <numbers>

#include "swarmloc/sensing/measurement_buffer.hpp"

using namespace swarmloc::sensing;
using namespace std::chrono_literals;

namespace {
TimePoint ms(long long v) {
  return TimePoint{std::chrono::milliseconds(v)};
}
}  // namespace

TEST_CASE("at(t) interpolates linearly between the neighbouring samples") {
  MeasurementBuffer b;
  REQUIRE(b.push(ms(1000), 100.0).ok());
  REQUIRE(b.push(ms(1050), 200.0).ok());
  REQUIRE(b.push(ms(1100), 150.0).ok());
  CHECK(b.at(ms(1025)).value() == Approx(150.0));
  CHECK(b.at(ms(1075)).value() == Approx(175.0));
  CHECK(b.at(ms(1050)).value() == 200.0);  // exactly on a sample
  CHECK(b.at(ms(1000)).value() == 100.0);
  CHECK(b.at(ms(1100)).value() == 150.0);
}

TEST_CASE("no data is explicit: empty, too old, future and gap") {
  MeasurementBuffer b(BufferConfig{2s, 100ms, 0ns, 0.0});
  CHECK(b.at(ms(1000)).reason() == NoData::empty);
  REQUIRE(b.push(ms(1000), 1.0).ok());
  REQUIRE(b.push(ms(1050), 2.0).ok());
  REQUIRE(b.push(ms(1300), 3.0).ok());  // a 250 ms dropout
  CHECK_FALSE(b.at(ms(999)).ok());
  CHECK(b.at(ms(999)).reason() == NoData::too_old);
  CHECK(b.at(ms(1301)).reason() == NoData::future);
  CHECK(b.at(ms(1200)).reason() == NoData::gap);
  CHECK(b.at(ms(1040)).ok());
  CHECK(to_string(NoData::gap) == "gap");
}

TEST_CASE("a query a hair past the newest sample is served within the tolerance") {
  MeasurementBuffer b(BufferConfig{2s, 100ms, 2ms, 0.0});
  REQUIRE(b.push(ms(1000), 1.0).ok());
  REQUIRE(b.push(ms(1010), 2.0).ok());
  CHECK(b.at(ms(1011)).value() == 2.0);
  CHECK(b.at(ms(1013)).reason() == NoData::future);
}

TEST_CASE("samples older than max_age are evicted") {
  MeasurementBuffer b(BufferConfig{100ms, 50ms, 0ns, 0.0});
  for (int i = 0; i <= 30; ++i) REQUIRE(b.push(ms(1000 + 10 * i), i).ok());
  CHECK(b.oldest().t >= ms(1300 - 100));
  CHECK(b.size() <= 11);
  CHECK(b.at(ms(1100)).reason() == NoData::too_old);
  CHECK(b.at(ms(1250)).value() == Approx(25.0));
}

TEST_CASE("angles interpolate the short way round the circle") {
  MeasurementBuffer steps(BufferConfig{2s, 100ms, 0ns, 4096.0});
  REQUIRE(steps.push(ms(1000), 4090.0).ok());
  REQUIRE(steps.push(ms(1010), 6.0).ok());  // crossed 4095 -> 0: +12 steps, not -4084
  CHECK(steps.at(ms(1005)).value() == Approx(0.0).margin(1e-9));
  CHECK(steps.at(ms(1002)).value() == Approx(4092.4));
  MeasurementBuffer rad(BufferConfig{2s, 100ms, 0ns, 2 * std::numbers::pi});
  REQUIRE(rad.push(ms(1000), 3.1).ok());
  REQUIRE(rad.push(ms(1010), -3.1).ok());  // stored wrapped as 3.183
  const double mid = rad.at(ms(1005)).value();
  CHECK(mid == Approx(std::numbers::pi).margin(1e-9));
  // rate is unwrapped too: +0.083 rad in 10 ms
  CHECK(rad.rate_at(ms(1010), 10ms).value() == Approx((2 * std::numbers::pi - 6.2) / 0.01));
}

TEST_CASE("samples flagged invalid make the lookup invalid, not interpolated") {
  MeasurementBuffer b;
  REQUIRE(b.push(ms(1000), 5.0).ok());
  REQUIRE(b.push(ms(1050), 900.0, false).ok());  // taken while slewing
  REQUIRE(b.push(ms(1100), 6.0).ok());
  CHECK(b.at(ms(1025)).reason() == NoData::invalid);
  CHECK(b.at(ms(1050)).reason() == NoData::invalid);
  CHECK(b.at(ms(1000)).value() == 5.0);
}

TEST_CASE("pushes out of time order or with non-finite values are refused") {
  MeasurementBuffer b;
  REQUIRE(b.push(ms(1000), 1.0).ok());
  auto same = b.push(ms(1000), 2.0);
  REQUIRE_FALSE(same.ok());
  CHECK_THAT(same.error().message, Catch::Contains("not after"));
  CHECK_FALSE(b.push(ms(900), 2.0).ok());
  CHECK_FALSE(b.push(ms(1100), std::nan("")).ok());
  CHECK(b.size() == 1);
  CHECK_FALSE(MeasurementBuffer::create(BufferConfig{0s, 1ms, 0ns, 0.0}).ok());
  CHECK_FALSE(MeasurementBuffer::create(BufferConfig{1s, 1ms, 0ns, -1.0}).ok());
}
