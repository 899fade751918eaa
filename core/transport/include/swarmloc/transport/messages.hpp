// The three kinds of message a swarm exchanges (DESIGN.md §5, issue 7):
//   unit -> base : measurement (one range-bearing sample to a target)
//   base -> unit : pose (the base's estimate of a unit) and schedule (when its LiDAR may fire)
// Lengths in millimetres, angles in radians, times in seconds on the monotonic clock.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace swarmloc::transport {

// Version of the JSON payload ("v" field). A receiver rejects any other version with a
// reason instead of guessing at fields.
inline constexpr int kSchemaVersion = 1;

// Limits checked by the decoder (and by encode, so a sender cannot produce what a receiver
// would reject).
inline constexpr std::size_t kMaxPayloadBytes = 8192;
inline constexpr std::size_t kMaxIdLength = 32;
inline constexpr std::size_t kMaxScheduleSlots = 64;

enum class MessageKind : std::uint8_t { measurement, pose, schedule };
std::string_view to_string(MessageKind kind) noexcept;

// Every message belongs to one stream (unit, kind); `epoch` identifies one run of the
// sender (a restarted unit picks a new epoch and restarts seq at 0), `seq` counts up by one
// per message within the epoch, so a receiver tells a gap from a duplicate.
struct Header {
  std::string unit;         // the unit the stream is about (sender for measurements)
  std::uint64_t epoch = 0;
  std::uint64_t seq = 0;
  double t = 0.0;           // seconds, monotonic clock of the sender (image time for measurements)
};

struct Measurement {
  Header header;
  std::string target;       // unit or landmark id that was measured
  double rho = 0.0;         // centre-to-centre range, mm (sensor model applied)
  double theta = 0.0;       // bearing in the measuring unit's frame, rad, [-pi, pi)
  double sigma_rho = 0.0;   // mm, > 0
  double sigma_theta = 0.0; // rad, > 0
};

struct PoseEstimate {
  Header header;
  double x = 0.0;           // mm
  double y = 0.0;           // mm
  double phi = 0.0;         // rad; meaningless when !has_orientation
  bool has_orientation = true;  // false: only a position was observable (2x2 cov used)
  std::array<double, 9> cov{};  // row-major 3x3 over (x, y, phi); 2x2 block only when !has_orientation
  bool known = false;       // true for an anchor unit whose pose was given, not estimated
};

// Where the base expects a slot's target, seen from the unit (the moving swarm, issue 7): the
// unit's search for it starts at this bearing instead of sweeping blind. Optional within
// schema v1: a receiver that does not know it ignores it.
struct PointingHint {
  double bearing = 0.0;     // rad, in the unit's body frame (as Measurement::theta), [-pi, pi)
  double sigma = 0.0;       // rad, 1-sigma of that bearing, in (0, pi]
};

// One window during which the unit may fire its LiDAR; an empty target means any target.
struct ScheduleSlot {
  ScheduleSlot() = default;
  // Not an aggregate, so {target, start, end} without a hint stays warning-free.
  ScheduleSlot(std::string target_id, double start_s, double end_s, std::optional<PointingHint> pointing = std::nullopt)
      : target(std::move(target_id)), start(start_s), end(end_s), hint(pointing) {}

  std::string target;
  double start = 0.0;       // seconds, base clock
  double end = 0.0;         // seconds, > start
  std::optional<PointingHint> hint;  // only for a named target
};

struct Schedule {
  Header header;            // header.unit = the unit the schedule is for
  std::vector<ScheduleSlot> slots;
};

using Message = std::variant<Measurement, PoseEstimate, Schedule>;

MessageKind kind_of(const Message& m) noexcept;
const Header& header_of(const Message& m) noexcept;
Header& header_of(Message& m) noexcept;

// An id is 1..32 characters of [A-Za-z0-9_-]: it becomes an MQTT topic level, so '/', '+',
// '#' and NUL must never appear in it.
bool is_valid_id(std::string_view id) noexcept;

// MQTT topic of a stream: swarmloc/<swarm>/<unit>/<kind>.
std::string topic_for(std::string_view swarm, std::string_view unit, MessageKind kind);

}  // namespace swarmloc::transport
