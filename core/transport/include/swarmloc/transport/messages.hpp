// The kinds of message a swarm exchanges (docs/runtime.md):
//   unit -> base : measurement (one range-bearing sample to a target), time_request
//   base -> unit : pose (the base's estimate of a unit), schedule (when its LiDAR may fire),
//                  time_reply
// Lengths in millimetres, angles in radians. Every time on the wire is swarm time: seconds on
// the base station's clock. A unit converts its own clock's times to swarm time with the
// offset and drift it estimates from time_request / time_reply exchanges (core/timesync).
#pragma once

#include <array>
#include <cstdint>

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::transport {

// Version of the JSON payload ("v" field). A receiver rejects any other version with a
// reason instead of guessing at fields.
inline constexpr int kSchemaVersion = 1;

// Limits checked by the decoder (and by encode, so a sender cannot produce what a receiver
// would reject).
inline constexpr std::size_t kMaxPayloadBytes = 8192;
inline constexpr std::size_t kMaxIdLength = 32;
inline constexpr std::size_t kMaxScheduleSlots = 64;
// A measurement's standard deviations must be physically meaningful: no range sensor is better
// than 0.1 mm or worth using worse than 10 m, no bearing better than 1e-5 rad (0.1 mm at 10 m)
// or worse than pi. Outside these a weight 1/sigma^2 is either noise or overwhelms every other
// measurement (sigma 1e-300 made the whole estimate NaN).
inline constexpr double kMinSigmaRhoMm = 0.1;
inline constexpr double kMaxSigmaRhoMm = 10'000.0;
inline constexpr double kMinSigmaThetaRad = 1e-5;
inline constexpr double kMaxSigmaThetaRad = 3.141592653589793;

enum class MessageKind : std::uint8_t { measurement, pose, schedule, time_request, time_reply };
std::string_view to_string(MessageKind kind) noexcept;

// Every message belongs to one stream (unit, kind); `epoch` identifies one run of the
// sender (a restarted unit picks a new epoch and restarts seq at 0), `seq` counts up by one
// per message within the epoch, so a receiver tells a gap from a duplicate.
struct Header {
  std::string unit;  // the unit the stream is about (sender for measurements)
  std::uint64_t epoch = 0;
  std::uint64_t seq = 0;
  double t = 0.0;  // seconds, swarm time (image time for measurements)
  // Local, never encoded: the receiver's clock when its transport took the message off the
  // network (MQTT: on the network thread; in-process: at the modelled arrival). Zero on a
  // message that was not received. The time exchange's t4 is read from it, so the time a
  // message waits in the inbox for poll() does not count as network delay.
  hal::TimePoint received{};
};

struct Measurement {
  Header header;
  std::string target;        // unit or landmark id that was measured
  double rho = 0.0;          // centre-to-centre range, mm (sensor model applied)
  double theta = 0.0;        // bearing in the measuring unit's frame, rad, [-pi, pi)
  double sigma_rho = 0.0;    // mm, > 0
  double sigma_theta = 0.0;  // rad, > 0
};

struct PoseEstimate {
  Header header;
  double x = 0.0;               // mm
  double y = 0.0;               // mm
  double phi = 0.0;             // rad; meaningless when !has_orientation
  bool has_orientation = true;  // false: only a position was observable (2x2 cov used)
  std::array<double, 9>
      cov{};           // row-major 3x3 over (x, y, phi); 2x2 block only when !has_orientation
  bool known = false;  // true for an anchor unit whose pose was given, not estimated
  // The estimator's latest result for this unit was not finite: this is the last good pose,
  // sent again with its own (older) time t. Optional within schema v1 ("stale": true).
  bool stale = false;
};

// Where the base expects a slot's target, seen from the unit (the moving swarm): the
// unit's search for it starts at this bearing instead of sweeping blind. Optional within
// schema v1: a receiver that does not know it ignores it.
struct PointingHint {
  double bearing = 0.0;  // rad, in the unit's body frame (as Measurement::theta), [-pi, pi)
  double sigma = 0.0;    // rad, 1-sigma of that bearing, in (0, pi]
};

// One window during which the unit may fire its LiDAR; an empty target means any target.
struct ScheduleSlot {
  ScheduleSlot() = default;
  // Not an aggregate, so {target, start, end} without a hint stays warning-free.
  ScheduleSlot(std::string target_id, double start_s, double end_s,
               std::optional<PointingHint> pointing = std::nullopt)
      : target(std::move(target_id)), start(start_s), end(end_s), hint(pointing) {}

  std::string target;
  double start = 0.0;                // seconds, base clock
  double end = 0.0;                  // seconds, > start
  std::optional<PointingHint> hint;  // only for a named target
};

struct Schedule {
  Header header;  // header.unit = the unit the schedule is for
  std::vector<ScheduleSlot> slots;
};

// How well a unit's clock is tied to the base's (core/timesync), as the unit reports it in
// every time_request: the base shows it per unit.
struct SyncReport {
  bool synced = false;
  double offset_s = 0.0;      // swarm time - unit clock, at the newest sample
  double sigma_s = 0.0;       // 1-sigma of that offset, s
  double rtt_s = 0.0;         // round trip of the newest accepted exchange, s
  double drift_ppm = 0.0;     // unit clock rate error against the base's (fitted)
  double age_s = 0.0;         // since the newest accepted sample (unit clock)
  std::uint64_t samples = 0;  // accepted exchanges in the fit
};

// unit -> base: "what time is it?" (NTP's four timestamps, RFC 5905 §8). The unit keeps its
// send time t1 to itself, keyed by header.seq, so nothing on the wire is on its clock; header.t
// is the unit's current swarm-time estimate (0 while unsynced).
struct TimeRequest {
  Header header;    // header.unit = the asking unit, epoch = its run
  SyncReport sync;  // the unit's sync state when it asked
};

// base -> unit: the request's receive time t2 (the request's arrival at the base) and, in
// header.t, the reply's send time t3, both on the base's clock.
struct TimeReply {
  Header header;                    // header.unit = the asking unit, epoch = the BASE's run
  std::uint64_t request_epoch = 0;  // the request's header.epoch and seq, echoed
  std::uint64_t request_seq = 0;
  double t2 = 0.0;  // s, base clock, when the request arrived
};

using Message = std::variant<Measurement, PoseEstimate, Schedule, TimeRequest, TimeReply>;

MessageKind kind_of(const Message& m) noexcept;
const Header& header_of(const Message& m) noexcept;
Header& header_of(Message& m) noexcept;

// An id is 1..32 characters of [A-Za-z0-9_-]: it becomes an MQTT topic level, so '/', '+',
// '#' and NUL must never appear in it.
bool is_valid_id(std::string_view id) noexcept;

// MQTT topic of a stream: swarmloc/<swarm>/<unit>/<kind>.
std::string topic_for(std::string_view swarm, std::string_view unit, MessageKind kind);

}  // namespace swarmloc::transport
