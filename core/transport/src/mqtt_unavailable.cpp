// Built when libmosquitto is missing: the MQTT backend reports that it is unavailable.
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::transport {

struct MqttTransport::Impl {};

bool mqtt_available() noexcept {
  return false;
}

hal::Result<std::unique_ptr<MqttTransport>> MqttTransport::create(const MqttConfig&) {
  return hal::make_error(
      hal::ErrorKind::unsupported,
      "mqtt: this build has no MQTT backend (libmosquitto-dev was not found at configure time)");
}

MqttTransport::MqttTransport(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MqttTransport::~MqttTransport() = default;
hal::Status MqttTransport::publish(const Message&) {
  return hal::make_error(hal::ErrorKind::unsupported, "mqtt: unavailable");
}
hal::Status MqttTransport::subscribe(MessageKind, const std::string&, Handler) {
  return hal::make_error(hal::ErrorKind::unsupported, "mqtt: unavailable");
}
std::size_t MqttTransport::poll(std::chrono::milliseconds) {
  return 0;
}
bool MqttTransport::connected() const {
  return false;
}
TransportStats MqttTransport::stats() const {
  return {};
}
bool MqttTransport::wait_connected(std::chrono::milliseconds) {
  return false;
}
bool MqttTransport::flush(std::chrono::milliseconds) {
  return false;
}

}  // namespace swarmloc::transport
