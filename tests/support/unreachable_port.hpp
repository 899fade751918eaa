// Test helpers for "the broker is not there": loopback TCP ports that refuse a connection, or
// accept it and never say a word. Only 127.0.0.1; nothing reaches the network.
#pragma once

#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace swarmloc::test {

// A socket bound to a free 127.0.0.1 port. Without listen() a connection to it is refused (the
// kernel answers RST), and while it is held no other process can take the port and answer.
class UnreachablePort {
 public:
  explicit UnreachablePort(bool listening = false) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    REQUIRE(fd_ >= 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    REQUIRE(::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0);
    port_ = ntohs(a.sin_port);
    // Listening but never accepting: the kernel completes the handshake from the backlog and
    // the client's CONNECT is never answered (a port that is open but no MQTT broker).
    if (listening) REQUIRE(::listen(fd_, 8) == 0);
  }
  ~UnreachablePort() { ::close(fd_); }
  UnreachablePort(const UnreachablePort&) = delete;
  UnreachablePort& operator=(const UnreachablePort&) = delete;
  [[nodiscard]] int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

}  // namespace swarmloc::test
