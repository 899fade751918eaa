#include "secure_broker.hpp"

#include <fcntl.h>
#include <mosquitto.h>
#include <pwd.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "support/loopback.hpp"

extern char** environ;

namespace swarmloc::test {
namespace {

namespace fs = std::filesystem;

std::string find_tool(const char* name) {
  for (const char* d : {"/usr/sbin/", "/usr/bin/", "/usr/local/sbin/", "/usr/local/bin/"}) {
    const std::string p = std::string(d) + name;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

// Runs argv, stdout+stderr into `log`; true on exit status 0.
bool run(std::vector<std::string> args, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return false;
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The shipped config with this broker's paths and ports (its listeners in order); every other
// line as shipped.
bool write_config(const fs::path& shipped, const fs::path& out, const fs::path& dir,
                  const std::vector<int>& ports) {
  std::ifstream in(shipped);
  if (!in) return false;
  std::ofstream o(out);
  const fs::path creds = dir / "creds";
  std::string line;
  std::size_t listeners = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "listener" && listeners >= ports.size()) return false;  // one more than we know
    if (key == "listener")
      line = "listener " + std::to_string(ports[listeners++]) + " 127.0.0.1";
    else if (key == "cafile")
      line = "cafile " + (creds / "ca.crt").string();
    else if (key == "certfile")
      line = "certfile " + (creds / "server.crt").string();
    else if (key == "keyfile")
      line = "keyfile " + (creds / "server.key").string();
    else if (key == "password_file")
      line = "password_file " + (creds / "passwd").string();
    else if (key == "acl_file")
      line = "acl_file " + (dir / "acl").string();
    else if (key == "persistence_location")
      line = "persistence_location " + dir.string() + "/";
    else if (key == "log_dest")
      line = "log_dest stderr";
    o << line << "\n";
  }
  return listeners == ports.size();
}

// Credentials from the shipped script, made once per build tree and script version (making
// them costs ~1 s of openssl runs, every test case is a process of its own): creds/ is the
// script's output (server certificate names "localhost" only, so a client reaching the broker
// as 127.0.0.1 must fail host-name verification), rogue/ca.crt an unrelated CA.
fs::path credentials_cache(std::string& error) {
  const fs::path script = fs::path(SWARMLOC_SOURCE_DIR) / "scripts/mqtt-credentials";
  std::error_code ec;
  const auto stamp = std::to_string(fs::file_size(script, ec)) + "-" +
                     std::to_string(fs::last_write_time(script, ec).time_since_epoch().count());
  const fs::path root = fs::path(SWARMLOC_BINARY_DIR) / "tests/security";
  const std::string acl =
      (fs::path(SWARMLOC_SOURCE_DIR) / "deploy/mosquitto/swarmloc.acl").string();
  const auto acl_stamp = std::to_string(fs::file_size(acl, ec)) + "-" +
                         std::to_string(fs::last_write_time(acl, ec).time_since_epoch().count());
  const fs::path cache = root / ("credentials-certs-" + stamp + "-" + acl_stamp);
  if (fs::exists(cache / "rogue/ca.crt")) return cache;
  fs::create_directories(root, ec);
  const fs::path tmp = root / ("credentials-tmp-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp / "rogue", ec);
  const fs::path log = tmp / "setup.log";
  if (!run({"/bin/bash", script.string(), "--out", (tmp / "creds").string(), "--host", "localhost",
            "--swarm", "sec", "--client-certs", "S1", "S2", "S3", "S9"},
           log) ||
      !run({find_tool("openssl"), "req", "-x509", "-newkey", "ec", "-pkeyopt",
            "ec_paramgen_curve:prime256v1", "-nodes", "-keyout", (tmp / "rogue/ca.key").string(),
            "-out", (tmp / "rogue/ca.crt").string(), "-subj", "/CN=rogue CA", "-days", "2"},
           log)) {
    error = "scripts/mqtt-credentials / openssl failed: " + slurp(log);
    return {};
  }
  // Parallel test processes race here; rename is atomic and the loser uses the winner's copy.
  fs::rename(tmp, cache, ec);
  if (ec) fs::remove_all(tmp, ec);
  return cache;
}

}  // namespace

std::string SecureBroker::missing_tool() {
  for (const char* t : {"mosquitto", "mosquitto_passwd", "openssl"})
    if (find_tool(t).empty()) return t;
  return "";
}

SecureBroker::SecureBroker() {
  char tmpl[] = "/tmp/swarmloc-secure-broker-XXXXXX";
  if (!::mkdtemp(tmpl)) {
    error_ = "mkdtemp failed";
    return;
  }
  dir_ = tmpl;
  port_ = free_port();
  do cert_port_ = free_port();
  while (cert_port_ == port_);
  std::error_code ec;
  const fs::path cache = credentials_cache(error_);
  if (cache.empty()) return;
  fs::copy(cache, dir_, fs::copy_options::recursive, ec);
  if (ec) {
    error_ = "cannot copy " + cache.string() + ": " + ec.message();
    return;
  }
  // The ACL as the script writes it from deploy/mosquitto/swarmloc.acl, for swarm "sec".
  fs::copy_file(dir_ / "creds" / "acl", dir_ / "acl", ec);
  if (ec || !write_config(fs::path(SWARMLOC_SOURCE_DIR) / "deploy/mosquitto/swarmloc.conf",
                          dir_ / "mosquitto.conf", dir_, {port_, cert_port_})) {
    error_ = "cannot copy the shipped deploy/mosquitto files";
    return;
  }
  // Started as root, mosquitto drops to its own user before it reads the key and password file
  // (which the script made 0600): hand them over, as docs/security.md tells an installer to.
  if (::geteuid() == 0) {
    if (const passwd* pw = ::getpwnam("mosquitto")) {
      for (const auto& e : fs::recursive_directory_iterator(dir_))
        if (::chown(e.path().c_str(), pw->pw_uid, pw->pw_gid) != 0)
          error_ = "chown " + e.path().string() + " failed";
      if (::chown(dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) error_ = "chown failed";
    }
  }
}

SecureBroker::~SecureBroker() {
  stop();
  std::error_code ec;
  if (!dir_.empty()) fs::remove_all(dir_, ec);
}

std::string SecureBroker::password(const std::string& user) const {
  std::ifstream f(password_file(user));
  std::string line;
  std::getline(f, line);
  return line;
}

std::string SecureBroker::log() const {
  return slurp(dir_ / "broker.log");
}

bool SecureBroker::start() {
  const std::string bin = find_tool("mosquitto");
  if (bin.empty() || !error_.empty() || port_ == 0) return false;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string log = (dir_ / "broker.log").string();
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  std::string a0 = bin, a1 = "-c", a2 = (dir_ / "mosquitto.conf").string();
  char* argv[] = {a0.data(), a1.data(), a2.data(), nullptr};
  const int rc = ::posix_spawn(&pid_, bin.c_str(), &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    pid_ = -1;
    return false;
  }
  for (int i = 0; i < 300; ++i) {  // up to 3 s
    if (accepts(port_) && accepts(cert_port_)) return true;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {  // exited: bad config, unreadable file
      pid_ = -1;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds{10});
  }
  return false;
}

void SecureBroker::stop() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

void raw_publish(const SecureBroker& b, const std::string& user, const std::string& topic,
                 const std::string& payload, bool retain) {
  mosquitto_lib_init();
  mosquitto* m = mosquitto_new(nullptr, true, nullptr);
  REQUIRE(m);
  REQUIRE(mosquitto_username_pw_set(m, user.c_str(), b.password(user).c_str()) == MOSQ_ERR_SUCCESS);
  REQUIRE(mosquitto_tls_set(m, b.ca_file().c_str(), nullptr, nullptr, nullptr, nullptr) ==
          MOSQ_ERR_SUCCESS);
  REQUIRE(mosquitto_connect(m, "localhost", b.port(), 5) == MOSQ_ERR_SUCCESS);
  int mid = 0;
  REQUIRE(mosquitto_publish(m, &mid, topic.c_str(), static_cast<int>(payload.size()),
                            payload.data(), 1, retain) == MOSQ_ERR_SUCCESS);
  for (int i = 0; i < 20; ++i) mosquitto_loop(m, 20, 1);  // CONNACK, PUBLISH, PUBACK
  mosquitto_disconnect(m);
  mosquitto_destroy(m);
}

}  // namespace swarmloc::test
