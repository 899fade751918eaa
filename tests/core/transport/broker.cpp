#include "broker.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "support/loopback.hpp"

extern char** environ;

namespace swarmloc::test {

Broker::Broker() {
  char tmpl[] = "/tmp/swarmloc-broker-XXXXXX";
  if (::mkdtemp(tmpl)) dir_ = tmpl;
  // Started as root, mosquitto drops privileges to its own user: it must still be able to
  // write its persistence file here, or a restart silently loses queued messages.
  if (!dir_.empty()) ::chmod(dir_.c_str(), 0777);
  port_ = free_port();
}

Broker::~Broker() {
  stop();
  std::error_code ec;
  if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
}

std::string Broker::binary() {
  for (const char* p : {"/usr/sbin/mosquitto", "/usr/bin/mosquitto", "/usr/local/sbin/mosquitto"})
    if (::access(p, X_OK) == 0) return p;
  return "";
}

bool Broker::start() {
  const std::string bin = binary();
  if (bin.empty() || dir_.empty() || port_ == 0) return false;
  const std::string conf = dir_ + "/mosquitto.conf";
  {
    std::ofstream f(conf);
    f << "listener " << port_ << " 127.0.0.1\n"
      << "allow_anonymous true\n"
      << "persistence true\n"
      << "persistence_location " << dir_ << "/\n"
      << "log_dest none\n";
    if (autosave_s_ >= 0) f << "autosave_interval " << autosave_s_ << "\n";
  }
  std::string a0 = bin, a1 = "-c", a2 = conf;
  char* argv[] = {a0.data(), a1.data(), a2.data(), nullptr};
  if (::posix_spawn(&pid_, bin.c_str(), nullptr, nullptr, argv, environ) != 0) {
    pid_ = -1;
    return false;
  }
  for (int i = 0; i < 200; ++i) {  // up to 2 s
    if (accepts(port_)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds{10});
  }
  return false;
}

void Broker::stop() {
  end(SIGTERM);
}

void Broker::kill() {
  end(SIGKILL);
}

void Broker::end(int signal) {
  if (pid_ <= 0) return;
  ::kill(pid_, signal);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

}  // namespace swarmloc::test
