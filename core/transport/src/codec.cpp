#include "swarmloc/transport/codec.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

namespace swarmloc::transport {
namespace {

using hal::ErrorKind;
using nlohmann::json;

// Plausibility bounds: far beyond anything physical (LIDAR-Lite v3 reads at most 40 m),
// tight enough that an overflowed or forged number is refused.
constexpr double kMaxRangeMm = 100'000.0;
constexpr double kMaxCoordinateMm = 1e9;
constexpr double kMaxTimeS = 1e10;
constexpr double kAngleSlack = 1e-9;
// A crystal is ±100 ppm at worst; a fitted drift beyond ±10 % is no clock.
constexpr double kMaxDriftPpm = 1e5;

hal::Error bad(ErrorKind kind, std::string_view kind_name, std::string_view field,
               std::string why) {
  return hal::make_error(kind, fmt::format("{}.{}: {}", kind_name, field, why));
}

// ---- checks shared by validate() and decode() --------------------------------------------

struct Checker {
  ErrorKind error_kind;
  std::string_view kind_name;

  hal::Status id(std::string_view field, std::string_view v, bool allow_empty = false) const {
    if (allow_empty && v.empty()) return {};
    if (!is_valid_id(v))
      return bad(
          error_kind, kind_name, field,
          fmt::format("'{}' is not an id (1-{} of [A-Za-z0-9_-])", v.substr(0, 40), kMaxIdLength));
    return {};
  }
  hal::Status number(std::string_view field, double v, double lo, double hi,
                     bool lo_open = false) const {
    if (!std::isfinite(v)) return bad(error_kind, kind_name, field, "must be a finite number");
    if (v < lo || (lo_open && v == lo) || v > hi)
      return bad(error_kind, kind_name, field,
                 fmt::format("{} is outside {}{}, {}]", v, lo_open ? "(" : "[", lo, hi));
    return {};
  }
  hal::Status header(const Header& h) const {
    SWARMLOC_TRY(id("unit", h.unit));
    return number("t", h.t, 0.0, kMaxTimeS);
  }
};

hal::Status check(const Checker& c, const Measurement& m) {
  SWARMLOC_TRY(c.header(m.header));
  SWARMLOC_TRY(c.id("target", m.target));
  if (m.target == m.header.unit)
    return bad(c.error_kind, c.kind_name, "target", "a unit cannot measure itself");
  SWARMLOC_TRY(c.number("rho", m.rho, 0.0, kMaxRangeMm, true));
  SWARMLOC_TRY(
      c.number("theta", m.theta, -std::numbers::pi - kAngleSlack, std::numbers::pi + kAngleSlack));
  SWARMLOC_TRY(c.number("sigma_rho", m.sigma_rho, kMinSigmaRhoMm, kMaxSigmaRhoMm));
  return c.number("sigma_theta", m.sigma_theta, kMinSigmaThetaRad, kMaxSigmaThetaRad);
}

hal::Status check(const Checker& c, const PoseEstimate& p) {
  SWARMLOC_TRY(c.header(p.header));
  SWARMLOC_TRY(c.number("x", p.x, -kMaxCoordinateMm, kMaxCoordinateMm));
  SWARMLOC_TRY(c.number("y", p.y, -kMaxCoordinateMm, kMaxCoordinateMm));
  const int n = p.has_orientation ? 3 : 2;
  if (p.has_orientation)
    SWARMLOC_TRY(
        c.number("phi", p.phi, -std::numbers::pi - kAngleSlack, std::numbers::pi + kAngleSlack));
  for (int r = 0; r < n; ++r) {
    for (int k = 0; k < n; ++k) {
      const double v = p.cov[static_cast<std::size_t>(r * 3 + k)];
      const std::string field = fmt::format("cov[{}][{}]", r, k);
      if (!std::isfinite(v))
        return bad(c.error_kind, c.kind_name, field, "must be a finite number");
      if (r == k && v < 0)
        return bad(c.error_kind, c.kind_name, field, fmt::format("variance {} is negative", v));
      const double w = p.cov[static_cast<std::size_t>(k * 3 + r)];
      if (std::abs(v - w) > 1e-9 * (1.0 + std::abs(v) + std::abs(w)))
        return bad(c.error_kind, c.kind_name, field, "covariance is not symmetric");
    }
  }
  return {};
}

hal::Status check(const Checker& c, const Schedule& s) {
  SWARMLOC_TRY(c.header(s.header));
  if (s.slots.size() > kMaxScheduleSlots)
    return bad(c.error_kind, c.kind_name, "slots",
               fmt::format("{} slots, at most {} allowed", s.slots.size(), kMaxScheduleSlots));
  for (std::size_t i = 0; i < s.slots.size(); ++i) {
    const auto& slot = s.slots[i];
    const std::string prefix = fmt::format("slots[{}]", i);
    SWARMLOC_TRY(c.id(prefix + ".target", slot.target, true));
    SWARMLOC_TRY(c.number(prefix + ".start", slot.start, 0.0, kMaxTimeS));
    SWARMLOC_TRY(c.number(prefix + ".end", slot.end, slot.start, kMaxTimeS, true));
    if (slot.hint) {
      if (slot.target.empty())
        return bad(c.error_kind, c.kind_name, prefix + ".hint",
                   "a pointing hint needs a named target");
      SWARMLOC_TRY(c.number(prefix + ".hint.bearing", slot.hint->bearing,
                            -std::numbers::pi - kAngleSlack, std::numbers::pi + kAngleSlack));
      // σ > π says nothing a blind search does not: the base leaves such a hint out.
      SWARMLOC_TRY(c.number(prefix + ".hint.sigma", slot.hint->sigma, 0.0, std::numbers::pi, true));
    }
  }
  return {};
}

hal::Status check(const Checker& c, const TimeRequest& r) {
  SWARMLOC_TRY(c.header(r.header));
  const SyncReport& s = r.sync;
  SWARMLOC_TRY(c.number("sync.offset_s", s.offset_s, -kMaxTimeS, kMaxTimeS));
  SWARMLOC_TRY(c.number("sync.sigma_s", s.sigma_s, 0.0, kMaxTimeS));
  SWARMLOC_TRY(c.number("sync.rtt_s", s.rtt_s, 0.0, kMaxTimeS));
  SWARMLOC_TRY(c.number("sync.drift_ppm", s.drift_ppm, -kMaxDriftPpm, kMaxDriftPpm));
  return c.number("sync.age_s", s.age_s, 0.0, kMaxTimeS);
}

hal::Status check(const Checker& c, const TimeReply& r) {
  SWARMLOC_TRY(c.header(r.header));
  // The request arrived before the reply left (both on the base's clock).
  return c.number("t2", r.t2, 0.0, r.header.t);
}

hal::Status check_any(ErrorKind error_kind, const Message& m) {
  const Checker c{error_kind, to_string(kind_of(m))};
  return std::visit([&](const auto& v) { return check(c, v); }, m);
}

// ---- JSON field readers (decode side) ----------------------------------------------------

struct Reader {
  const json& j;
  std::string_view kind_name;

  hal::Error missing(std::string_view field) const {
    return bad(ErrorKind::protocol, kind_name, field, "missing");
  }
  hal::Result<double> number(std::string_view field) const {
    auto it = j.find(field);
    if (it == j.end()) return missing(field);
    if (!it->is_number()) return bad(ErrorKind::protocol, kind_name, field, "must be a number");
    return it->get<double>();
  }
  hal::Result<std::uint64_t> count(std::string_view field) const {
    auto it = j.find(field);
    if (it == j.end()) return missing(field);
    if (!it->is_number_unsigned())
      return bad(ErrorKind::protocol, kind_name, field, "must be a non-negative integer");
    return it->get<std::uint64_t>();
  }
  hal::Result<std::string> text(std::string_view field) const {
    auto it = j.find(field);
    if (it == j.end()) return missing(field);
    if (!it->is_string()) return bad(ErrorKind::protocol, kind_name, field, "must be a string");
    return it->get<std::string>();
  }
};

hal::Result<Header> read_header(const Reader& r) {
  Header h;
  SWARMLOC_TRY_ASSIGN(auto unit, r.text("unit"));
  h.unit = std::move(unit);
  if (r.j.contains("epoch")) {
    SWARMLOC_TRY_ASSIGN(auto epoch, r.count("epoch"));
    h.epoch = epoch;
  }
  SWARMLOC_TRY_ASSIGN(auto seq, r.count("seq"));
  h.seq = seq;
  SWARMLOC_TRY_ASSIGN(auto t, r.number("t"));
  h.t = t;
  return h;
}

// One statement (safe as an unbraced if's body): the value moved into dst, or return the error.
#define SWARMLOC_READ(dst, expr)    \
  do {                              \
    SWARMLOC_TRY_ASSIGN(dst, expr); \
  } while (0)

hal::Result<Message> read_measurement(const Reader& r) {
  Measurement m;
  SWARMLOC_READ(m.header, read_header(r));
  SWARMLOC_READ(m.target, r.text("target"));
  SWARMLOC_READ(m.rho, r.number("rho"));
  SWARMLOC_READ(m.theta, r.number("theta"));
  SWARMLOC_READ(m.sigma_rho, r.number("sigma_rho"));
  SWARMLOC_READ(m.sigma_theta, r.number("sigma_theta"));
  return Message{std::move(m)};
}

hal::Result<Message> read_pose(const Reader& r) {
  PoseEstimate p;
  SWARMLOC_READ(p.header, read_header(r));
  SWARMLOC_READ(p.x, r.number("x"));
  SWARMLOC_READ(p.y, r.number("y"));
  p.has_orientation = r.j.contains("phi");
  if (p.has_orientation) SWARMLOC_READ(p.phi, r.number("phi"));
  if (r.j.contains("known")) {
    if (!r.j["known"].is_boolean())
      return bad(ErrorKind::protocol, r.kind_name, "known", "must be true or false");
    p.known = r.j["known"].get<bool>();
  }
  if (r.j.contains("stale")) {
    if (!r.j["stale"].is_boolean())
      return bad(ErrorKind::protocol, r.kind_name, "stale", "must be true or false");
    p.stale = r.j["stale"].get<bool>();
  }
  auto it = r.j.find("cov");
  if (it == r.j.end()) return r.missing("cov");
  const std::size_t n = p.has_orientation ? 3 : 2;
  if (!it->is_array() || it->size() != n * n)
    return bad(ErrorKind::protocol, r.kind_name, "cov",
               fmt::format("must be an array of {} numbers ({}x{} row-major{})", n * n, n, n,
                           p.has_orientation ? "" : ", no phi given"));
  for (std::size_t i = 0; i < n * n; ++i) {
    const auto& v = (*it)[i];
    if (!v.is_number())
      return bad(ErrorKind::protocol, r.kind_name, fmt::format("cov[{}]", i), "must be a number");
    p.cov[(i / n) * 3 + i % n] = v.get<double>();
  }
  return Message{std::move(p)};
}

hal::Result<Message> read_schedule(const Reader& r) {
  Schedule s;
  SWARMLOC_READ(s.header, read_header(r));
  auto it = r.j.find("slots");
  if (it == r.j.end()) return r.missing("slots");
  if (!it->is_array()) return bad(ErrorKind::protocol, r.kind_name, "slots", "must be an array");
  if (it->size() > kMaxScheduleSlots)
    return bad(ErrorKind::protocol, r.kind_name, "slots",
               fmt::format("{} slots, at most {} allowed", it->size(), kMaxScheduleSlots));
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& js = (*it)[i];
    const std::string name = fmt::format("schedule.slots[{}]", i);
    if (!js.is_object()) return hal::make_error(ErrorKind::protocol, name + ": must be an object");
    const Reader sr{js, name};
    ScheduleSlot slot;
    if (js.contains("target")) SWARMLOC_READ(slot.target, sr.text("target"));
    SWARMLOC_READ(slot.start, sr.number("start"));
    SWARMLOC_READ(slot.end, sr.number("end"));
    // Optional within v1: a sender without hints omits it, and a receiver built before it
    // ignores the unknown key (decode() only reads the fields it knows).
    if (auto h = js.find("hint"); h != js.end()) {
      if (!h->is_object())
        return hal::make_error(ErrorKind::protocol,
                               name + ".hint: must be an object {bearing, sigma}");
      const std::string hint_name = name + ".hint";
      const Reader hr{*h, hint_name};
      PointingHint hint;
      SWARMLOC_READ(hint.bearing, hr.number("bearing"));
      SWARMLOC_READ(hint.sigma, hr.number("sigma"));
      slot.hint = hint;
    }
    s.slots.push_back(std::move(slot));
  }
  return Message{std::move(s)};
}

hal::Result<Message> read_time_request(const Reader& r) {
  TimeRequest q;
  SWARMLOC_READ(q.header, read_header(r));
  auto it = r.j.find("sync");
  if (it == r.j.end()) return r.missing("sync");
  if (!it->is_object()) return bad(ErrorKind::protocol, r.kind_name, "sync", "must be an object");
  const std::string name = std::string(r.kind_name) + ".sync";
  const Reader sr{*it, name};
  SyncReport& s = q.sync;
  auto synced = it->find("synced");
  if (synced == it->end()) return sr.missing("synced");
  if (!synced->is_boolean())
    return bad(ErrorKind::protocol, name, "synced", "must be true or false");
  s.synced = synced->get<bool>();
  SWARMLOC_READ(s.offset_s, sr.number("offset_s"));
  SWARMLOC_READ(s.sigma_s, sr.number("sigma_s"));
  SWARMLOC_READ(s.rtt_s, sr.number("rtt_s"));
  SWARMLOC_READ(s.drift_ppm, sr.number("drift_ppm"));
  SWARMLOC_READ(s.age_s, sr.number("age_s"));
  SWARMLOC_READ(s.samples, sr.count("samples"));
  return Message{std::move(q)};
}

hal::Result<Message> read_time_reply(const Reader& r) {
  TimeReply p;
  SWARMLOC_READ(p.header, read_header(r));
  SWARMLOC_READ(p.request_epoch, r.count("request_epoch"));
  SWARMLOC_READ(p.request_seq, r.count("request_seq"));
  SWARMLOC_READ(p.t2, r.number("t2"));
  return Message{std::move(p)};
}

#undef SWARMLOC_READ

// ---- encode ------------------------------------------------------------------------------

void write_header(json& j, MessageKind kind, const Header& h) {
  j["v"] = kSchemaVersion;
  j["kind"] = to_string(kind);
  j["unit"] = h.unit;
  j["epoch"] = h.epoch;
  j["seq"] = h.seq;
  j["t"] = h.t;
}

json to_json(const Measurement& m) {
  json j;
  write_header(j, MessageKind::measurement, m.header);
  j["target"] = m.target;
  j["rho"] = m.rho;
  j["theta"] = m.theta;
  j["sigma_rho"] = m.sigma_rho;
  j["sigma_theta"] = m.sigma_theta;
  return j;
}

json to_json(const PoseEstimate& p) {
  json j;
  write_header(j, MessageKind::pose, p.header);
  j["x"] = p.x;
  j["y"] = p.y;
  const std::size_t n = p.has_orientation ? 3 : 2;
  if (p.has_orientation) j["phi"] = p.phi;
  json cov = json::array();
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) cov.push_back(p.cov[r * 3 + c]);
  j["cov"] = std::move(cov);
  j["known"] = p.known;
  if (p.stale) j["stale"] = true;
  return j;
}

json to_json(const Schedule& s) {
  json j;
  write_header(j, MessageKind::schedule, s.header);
  json slots = json::array();
  for (const auto& slot : s.slots) {
    json js{{"start", slot.start}, {"end", slot.end}};
    if (!slot.target.empty()) js["target"] = slot.target;
    if (slot.hint) js["hint"] = {{"bearing", slot.hint->bearing}, {"sigma", slot.hint->sigma}};
    slots.push_back(std::move(js));
  }
  j["slots"] = std::move(slots);
  return j;
}

json to_json(const TimeRequest& q) {
  json j;
  write_header(j, MessageKind::time_request, q.header);
  const SyncReport& s = q.sync;
  j["sync"] = {{"synced", s.synced},  {"offset_s", s.offset_s},   {"sigma_s", s.sigma_s},
               {"rtt_s", s.rtt_s},    {"drift_ppm", s.drift_ppm}, {"age_s", s.age_s},
               {"samples", s.samples}};
  return j;
}

json to_json(const TimeReply& p) {
  json j;
  write_header(j, MessageKind::time_reply, p.header);
  j["request_epoch"] = p.request_epoch;
  j["request_seq"] = p.request_seq;
  j["t2"] = p.t2;
  return j;
}

}  // namespace

hal::Status validate(const Message& message) {
  return check_any(ErrorKind::invalid_argument, message);
}

hal::Result<std::string> encode(const Message& message) {
  SWARMLOC_TRY(validate(message));
  std::string out = std::visit([](const auto& v) { return to_json(v).dump(); }, message);
  if (out.size() > kMaxPayloadBytes)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: payload of {} bytes exceeds {} bytes",
                                       to_string(kind_of(message)), out.size(), kMaxPayloadBytes));
  return out;
}

hal::Result<Message> decode(std::string_view payload) {
  if (payload.size() > kMaxPayloadBytes)
    return hal::make_error(ErrorKind::protocol, fmt::format("payload of {} bytes exceeds {} bytes",
                                                            payload.size(), kMaxPayloadBytes));
  const json j = json::parse(payload.begin(), payload.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return hal::make_error(ErrorKind::protocol, "payload is not valid JSON");
  if (!j.is_object()) return hal::make_error(ErrorKind::protocol, "payload is not a JSON object");
  auto v = j.find("v");
  if (v == j.end()) return hal::make_error(ErrorKind::protocol, "v: schema version missing");
  if (!v->is_number_integer() || v->get<std::int64_t>() != kSchemaVersion)
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("v: unsupported schema version {} (this build reads {})",
                                       v->dump(), kSchemaVersion));
  auto k = j.find("kind");
  if (k == j.end() || !k->is_string())
    return hal::make_error(ErrorKind::protocol, "kind: missing or not a string");
  const std::string kind = k->get<std::string>();
  hal::Result<Message> m = hal::make_error(ErrorKind::protocol, "");
  if (kind == "measurement") {
    m = read_measurement(Reader{j, "measurement"});
  } else if (kind == "pose") {
    m = read_pose(Reader{j, "pose"});
  } else if (kind == "schedule") {
    m = read_schedule(Reader{j, "schedule"});
  } else if (kind == "time_request") {
    m = read_time_request(Reader{j, "time_request"});
  } else if (kind == "time_reply") {
    m = read_time_reply(Reader{j, "time_reply"});
  } else {
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("kind: unknown message kind '{}'", kind.substr(0, 40)));
  }
  if (!m) return m;
  SWARMLOC_TRY(check_any(ErrorKind::protocol, *m));
  return m;
}

}  // namespace swarmloc::transport
