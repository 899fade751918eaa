// A minimal MQTT 3.1.1 server on 127.0.0.1 that accepts one client's connection and refuses
// every SUBSCRIBE (SUBACK return code 0x80, MQTT 3.1.1 §3.9.3), as brokers such as EMQX and
// VerneMQ answer an ACL-denied subscription. Mosquitto with an acl_file never refuses (it
// filters deliveries instead), so the real broker of the other tests cannot show this.
#pragma once

#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace swarmloc::test {

class RefusingBroker {
 public:
  RefusingBroker() {
    listen_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    REQUIRE(::bind(listen_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    REQUIRE(::listen(listen_, 4) == 0);
    REQUIRE(::getsockname(listen_, reinterpret_cast<sockaddr*>(&a), &len) == 0);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { serve(); });
  }
  ~RefusingBroker() {
    stop_ = true;
    thread_.join();
    ::close(listen_);
  }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] int subscribes() const { return subscribes_; }

 private:
  bool read_exact(int fd, std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      pollfd pf{fd, POLLIN, 0};
      if (::poll(&pf, 1, 50) <= 0) {
        if (stop_) return false;
        continue;
      }
      const auto r = ::read(fd, p, n);
      if (r <= 0) return false;
      p += r;
      n -= static_cast<std::size_t>(r);
    }
    return true;
  }
  void send(int fd, std::vector<std::uint8_t> bytes) {
    (void)!::write(fd, bytes.data(), bytes.size());
  }
  void serve() {
    int fd = -1;
    while (!stop_ && fd < 0) {
      pollfd pf{listen_, POLLIN, 0};
      if (::poll(&pf, 1, 50) > 0) fd = ::accept(listen_, nullptr, nullptr);
    }
    while (!stop_ && fd >= 0) {
      std::uint8_t type = 0;
      if (!read_exact(fd, &type, 1)) break;
      std::size_t length = 0, shift = 0;  // the remaining length: 7 bits per byte (§2.2.3)
      for (std::uint8_t b = 0x80; b & 0x80; shift += 7) {
        if (!read_exact(fd, &b, 1)) return ::close(fd), void();
        length |= static_cast<std::size_t>(b & 0x7f) << shift;
      }
      std::vector<std::uint8_t> body(length);
      if (length > 0 && !read_exact(fd, body.data(), length)) break;
      switch (type & 0xf0) {
        case 0x10:
          send(fd, {0x20, 0x02, 0x00, 0x00});
          break;    // CONNECT -> CONNACK accepted
        case 0x80:  // SUBSCRIBE -> SUBACK failure
          ++subscribes_;
          send(fd, {0x90, 0x03, body.at(0), body.at(1), 0x80});
          break;
        case 0xc0:
          send(fd, {0xd0, 0x00});
          break;  // PINGREQ -> PINGRESP
        case 0xe0:
          stop_ = true;
          break;  // DISCONNECT
        default:
          break;
      }
    }
    if (fd >= 0) ::close(fd);
  }

  int listen_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> subscribes_{0};
  std::thread thread_;
};

}  // namespace swarmloc::test
