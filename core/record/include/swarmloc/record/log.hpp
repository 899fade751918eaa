// The base station's log: everything it took in and sent out, so a run can be replayed through
// any estimator (docs/replay.md has the format, record by record).
//
// JSON Lines: one JSON object per line, its "type" first. A record is written with one
// write(2) of the whole line, so a process killed at any instant (kill -9) leaves every record
// it had written complete and at most a torn last line, which the reader reports and skips.
// Times are integers, "t_ns": nanoseconds of the base station's clock (swarm time), exact where
// a double of seconds since the epoch is not. Messages are the wire codec's own JSON
// (transport/codec.hpp), so a log holds exactly what crossed the network.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "swarmloc/geometry/pose2.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/messages.hpp"

namespace swarmloc::record {

inline constexpr std::string_view kLogFormat = "swarmloc-log";
// Changes when a record's field changes meaning or becomes required; a record type or an
// optional field added within a version is skipped by readers that predate it.
inline constexpr int kLogVersion = 1;

// The true state of the world at one instant (the simulator's records only).
struct Truth {
  std::map<std::string, geometry::Pose2> units;
  std::map<std::string, Eigen::Vector2d> landmarks;
};

[[nodiscard]] std::int64_t to_ns(hal::TimePoint t);
[[nodiscard]] hal::TimePoint from_ns(std::int64_t ns);

// Appends records to a new file. Thread-safe (one write per record under a lock). A write
// that fails is counted and its error kept; the caller (the base station's loop) goes on.
class LogWriter {
 public:
  // Creates (or truncates) `file`, mode 0644.
  [[nodiscard]] static hal::Result<std::unique_ptr<LogWriter>> create(
      const std::filesystem::path& file);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // The first record: {"type": "header", "format": "swarmloc-log", "version": 1, ...fields}.
  hal::Status header(const nlohmann::json& fields);
  // A message the base station received ("rx") or sent ("tx"), at time t on its clock. `poll`:
  // which of the base's transport polls handed it over (rx), so a replay hands over together
  // exactly what one poll did, even when two polls fall on the same nanosecond.
  hal::Status message(std::string_view type, hal::TimePoint t, const transport::Message& m,
                      std::optional<std::uint64_t> poll = std::nullopt);
  // The simulator's ground truth at t: {"type": "truth"} at each measurement, {"type":
  // "score"} where the simulator scored the base's estimate.
  hal::Status truth(std::string_view type, hal::TimePoint t, const Truth& truth);
  // Any other record: `record` must be an object with a string "type".
  hal::Status write(const nlohmann::json& record);

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::uint64_t records() const;
  [[nodiscard]] std::uint64_t failures() const;
  [[nodiscard]] std::optional<hal::Error> last_error() const;

 private:
  LogWriter(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  hal::Status write_line(std::string line);
  std::filesystem::path path_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::uint64_t records_ = 0, failures_ = 0;
  std::optional<hal::Error> last_error_;
};

// One record as read back.
struct LogRecord {
  std::string type;                           // "rx", "tx", "truth", "score", "end", ...
  std::size_t line = 0;                       // 1-based, for messages
  std::int64_t t_ns = 0;                      // every record but the header has one
  std::optional<std::uint64_t> poll;          // rx: the base's transport poll that handed it over
  nlohmann::json body;                        // the whole record
  std::optional<transport::Message> message;  // rx and tx, decoded by the wire codec
  std::optional<Truth> truth;                 // truth and score
};

// Reads a log record by record. The header is read by open(); a log of another format or a
// newer version is refused. Errors name the file and the line.
class LogReader {
 public:
  [[nodiscard]] static hal::Result<LogReader> open(const std::filesystem::path& file);
  // The next record, or nullopt at the end (also after a torn last line: see truncated()).
  [[nodiscard]] hal::Result<std::optional<LogRecord>> next();

  [[nodiscard]] const nlohmann::json& header() const { return header_; }
  // The last line had no newline and did not parse: a writer killed mid-record.
  [[nodiscard]] bool truncated() const { return truncated_; }
  [[nodiscard]] std::size_t lines() const { return line_; }
  // The share of the file read so far (progress).
  [[nodiscard]] double fraction_read() const;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::unique_ptr<std::ifstream> in_;
  nlohmann::json header_;
  std::size_t line_ = 0;
  std::uintmax_t size_ = 0;
  bool truncated_ = false;
};

}  // namespace swarmloc::record
