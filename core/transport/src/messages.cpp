#include "swarmloc/transport/messages.hpp"

#include <fmt/format.h>

namespace swarmloc::transport {

std::string_view to_string(MessageKind kind) noexcept {
  switch (kind) {
    case MessageKind::measurement:
      return "measurement";
    case MessageKind::pose:
      return "pose";
    case MessageKind::schedule:
      return "schedule";
    case MessageKind::time_request:
      return "time_request";
    case MessageKind::time_reply:
      return "time_reply";
  }
  return "unknown";
}

MessageKind kind_of(const Message& m) noexcept {
  return static_cast<MessageKind>(m.index());
}

const Header& header_of(const Message& m) noexcept {
  return std::visit([](const auto& v) -> const Header& { return v.header; }, m);
}

Header& header_of(Message& m) noexcept {
  return std::visit([](auto& v) -> Header& { return v.header; }, m);
}

bool is_valid_id(std::string_view id) noexcept {
  if (id.empty() || id.size() > kMaxIdLength) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string topic_for(std::string_view swarm, std::string_view unit, MessageKind kind) {
  return fmt::format("swarmloc/{}/{}/{}", swarm, unit, to_string(kind));
}

}  // namespace swarmloc::transport
