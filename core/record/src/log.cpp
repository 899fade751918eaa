#include "swarmloc/record/log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>
#include <cerrno>
#include <cmath>

#include "swarmloc/transport/codec.hpp"

namespace swarmloc::record {

namespace {

using hal::ErrorKind;
using nlohmann::json;

// A line longer than this is not a record any writer of this format makes (the largest, a
// header with a 20-unit config, is a few kilobytes): refused before it is parsed.
constexpr std::size_t kMaxLineBytes = 1 << 20;

json pose_json(const geometry::Pose2& p) {
  return json::array({p.x_mm, p.y_mm, p.phi_rad});
}

json truth_json(const Truth& truth) {
  json units = json::object(), landmarks = json::object();
  for (const auto& [id, p] : truth.units) units[id] = pose_json(p);
  for (const auto& [id, p] : truth.landmarks) landmarks[id] = json::array({p.x(), p.y()});
  return {{"units", units}, {"landmarks", landmarks}};
}

// An array of `n` finite numbers, or nullopt.
std::optional<std::vector<double>> numbers(const json& j, std::size_t n) {
  if (!j.is_array() || j.size() != n) return std::nullopt;
  std::vector<double> v;
  for (const auto& x : j) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) return std::nullopt;
    v.push_back(x.get<double>());
  }
  return v;
}

hal::Result<Truth> truth_of(const json& record) {
  Truth t;
  for (const char* key : {"units", "landmarks"}) {
    if (!record.contains(key)) continue;
    if (!record[key].is_object())
      return hal::make_error(ErrorKind::protocol, fmt::format("'{}': not an object", key));
    const bool unit = std::string_view(key) == "units";
    for (const auto& [id, v] : record[key].items()) {
      const auto n = numbers(v, unit ? 3 : 2);
      if (!n)
        return hal::make_error(ErrorKind::protocol, fmt::format("'{}.{}': not {} finite numbers",
                                                                key, id, unit ? 3 : 2));
      if (unit)
        t.units[id] = {(*n)[0], (*n)[1], (*n)[2]};
      else
        t.landmarks[id] = {(*n)[0], (*n)[1]};
    }
  }
  return t;
}

}  // namespace

std::int64_t to_ns(hal::TimePoint t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

hal::TimePoint from_ns(std::int64_t ns) {
  return hal::TimePoint(std::chrono::duration_cast<hal::Duration>(std::chrono::nanoseconds(ns)));
}

// ---- writer ---------------------------------------------------------------------------------

hal::Result<std::unique_ptr<LogWriter>> LogWriter::create(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return hal::errno_error("cannot create the log '" + file.string() + "'", errno);
  return std::unique_ptr<LogWriter>(new LogWriter(file, fd));
}

LogWriter::~LogWriter() {
  if (fd_ >= 0) ::close(fd_);
}

hal::Status LogWriter::write_line(std::string line) {
  line += '\n';
  std::lock_guard lock(mutex_);
  // One write(2) per record: the kernel has the whole line or none of it when the process dies
  // (a regular file takes a short write only when the disk is full; that is reported).
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ++failures_;
      last_error_ =
          hal::errno_error("cannot write the log '" + path_.string() + "'", n < 0 ? errno : ENOSPC);
      return *last_error_;
    }
    done += static_cast<std::size_t>(n);
  }
  ++records_;
  return {};
}

hal::Status LogWriter::header(const nlohmann::json& fields) {
  // "type", "format" and "version" first: `head -c 80` of a file says what it is.
  nlohmann::ordered_json h = {{"type", "header"}, {"format", kLogFormat}, {"version", kLogVersion}};
  for (const auto& [k, v] : fields.items()) h[k] = v;
  return write_line(h.dump());
}

hal::Status LogWriter::message(std::string_view type, hal::TimePoint t, const transport::Message& m,
                               std::optional<std::uint64_t> poll) {
  SWARMLOC_TRY_ASSIGN(const std::string payload, transport::encode(m));
  if (poll)
    return write_line(fmt::format(R"({{"type":"{}","t_ns":{},"poll":{},"msg":{}}})", type, to_ns(t),
                                  *poll, payload));
  return write_line(fmt::format(R"({{"type":"{}","t_ns":{},"msg":{}}})", type, to_ns(t), payload));
}

hal::Status LogWriter::truth(std::string_view type, hal::TimePoint t, const Truth& truth) {
  nlohmann::ordered_json j = {{"type", type}, {"t_ns", to_ns(t)}};
  const json body = truth_json(truth);
  j["units"] = body["units"];
  j["landmarks"] = body["landmarks"];
  return write_line(j.dump());
}

hal::Status LogWriter::write(const nlohmann::json& record) {
  if (!record.is_object() || !record.contains("type") || !record["type"].is_string())
    return hal::make_error(ErrorKind::invalid_argument, "log record: needs a string \"type\"");
  return write_line(record.dump());
}

std::uint64_t LogWriter::records() const {
  std::lock_guard lock(mutex_);
  return records_;
}

std::uint64_t LogWriter::failures() const {
  std::lock_guard lock(mutex_);
  return failures_;
}

std::optional<hal::Error> LogWriter::last_error() const {
  std::lock_guard lock(mutex_);
  return last_error_;
}

// ---- reader ---------------------------------------------------------------------------------

hal::Result<LogReader> LogReader::open(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    return hal::make_error(
        ErrorKind::not_found,
        fmt::format("log '{}': {}", file.string(),
                    std::filesystem::exists(file, ec) ? "not a regular file" : "no such file"));
  LogReader r;
  r.path_ = file;
  r.size_ = std::filesystem::file_size(file, ec);
  r.in_ = std::make_unique<std::ifstream>(file, std::ios::binary);
  if (!*r.in_) return hal::errno_error("cannot open the log '" + file.string() + "'", errno);
  SWARMLOC_TRY_ASSIGN(auto first, r.next());
  const auto bad = [&](const std::string& why) {
    return hal::make_error(ErrorKind::protocol, fmt::format("{}:1: {}", file.string(), why));
  };
  if (!first || first->type != "header") return bad("not a swarmloc log (no header record)");
  const json& h = first->body;
  if (h.value("format", "") != kLogFormat) return bad("not a swarmloc log (format)");
  if (!h.contains("version") || !h["version"].is_number_integer())
    return bad("header: 'version' must be an integer");
  if (h["version"].get<int>() > kLogVersion || h["version"].get<int>() < 1)
    return bad(fmt::format("log version {}; this swarmloc reads version {}",
                           h["version"].get<int>(), kLogVersion));
  r.header_ = h;
  return r;
}

double LogReader::fraction_read() const {
  const auto pos = in_->tellg();
  if (pos < 0 || size_ == 0) return 1.0;
  return std::min(1.0, static_cast<double>(pos) / static_cast<double>(size_));
}

hal::Result<std::optional<LogRecord>> LogReader::next() {
  std::string line;
  while (true) {
    if (!std::getline(*in_, line)) return std::optional<LogRecord>{};
    ++line_;
    if (!line.empty()) break;
  }
  const bool last_without_newline = in_->eof();
  const auto bad = [&](const std::string& why) {
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("{}:{}: {}", path_.string(), line_, why));
  };
  if (line.size() > kMaxLineBytes)
    return bad(fmt::format("record longer than {} bytes", kMaxLineBytes));
  LogRecord r;
  r.line = line_;
  r.body = json::parse(line, nullptr, false);
  if (r.body.is_discarded()) {
    if (last_without_newline) {  // the writer died mid-record: every record before it stands
      truncated_ = true;
      return std::optional<LogRecord>{};
    }
    return bad("not a JSON record");
  }
  if (!r.body.is_object() || !r.body.contains("type") || !r.body["type"].is_string())
    return bad("a record must be a JSON object with a string \"type\"");
  r.type = r.body["type"].get<std::string>();
  if (r.type == "header") return std::optional<LogRecord>{std::move(r)};
  if (!r.body.contains("t_ns") || !r.body["t_ns"].is_number_integer())
    return bad(fmt::format("{} record: 't_ns' must be an integer", r.type));
  r.t_ns = r.body["t_ns"].get<std::int64_t>();
  if (r.body.contains("poll")) {
    if (!r.body["poll"].is_number_unsigned())
      return bad(fmt::format("{} record: 'poll' must be an unsigned integer", r.type));
    r.poll = r.body["poll"].get<std::uint64_t>();
  }
  if (r.type == "rx" || r.type == "tx") {
    if (!r.body.contains("msg") || !r.body["msg"].is_object())
      return bad(fmt::format("{} record: 'msg' must be an object", r.type));
    auto m = transport::decode(r.body["msg"].dump());
    if (!m) return bad(fmt::format("{} record: {}", r.type, m.error().message));
    r.message = std::move(*m);
  } else if (r.type == "truth" || r.type == "score") {
    auto t = truth_of(r.body);
    if (!t) return bad(fmt::format("{} record: {}", r.type, t.error().message));
    r.truth = std::move(*t);
  }
  return std::optional<LogRecord>{std::move(r)};
}

}  // namespace swarmloc::record
