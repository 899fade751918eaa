// termios serial backend and pseudo-terminals.
#include "swarmloc/hal/linux/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <utility>

#include "termios2.hpp"
#include "unique_fd.hpp"

namespace swarmloc::hal::sys {

namespace {

using std::chrono::duration_cast;
using std::chrono::nanoseconds;

TimePoint monotonic_now() {
  return std::chrono::time_point_cast<Duration>(std::chrono::steady_clock::now());
}

timespec to_timespec(Duration d) {
  if (d < Duration::zero()) d = Duration::zero();
  const auto ns = d.count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

struct BaudCode {
  std::uint32_t baud;
  speed_t code;
};

// Every B<rate> constant glibc's <termios.h> offers. Neither glibc nor the kernel's termbits
// defines one above B4000000, so 4.5 Mbit/s (an XL430 rate) takes the BOTHER path.
constexpr std::array<BaudCode, 30> kStandardBauds{{
    {50, B50},           {75, B75},           {110, B110},         {134, B134},
    {150, B150},         {200, B200},         {300, B300},         {600, B600},
    {1200, B1200},       {1800, B1800},       {2400, B2400},       {4800, B4800},
    {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
    {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
    {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
    {3500000, B3500000}, {4000000, B4000000},
}};

std::optional<speed_t> standard_baud_code(std::uint32_t baud) {
  for (const auto& b : kStandardBauds)
    if (b.baud == baud) return b.code;
  return std::nullopt;
}

// A tty or pty master descriptor as a ByteStream. Non-blocking descriptor (VMIN = VTIME = 0
// plus O_NONBLOCK) and ppoll(2) for every wait, so a read sleeps in the kernel until a byte
// arrives or the absolute deadline passes; nothing busy-polls.
// With VMIN = VTIME = 0, n_tty_read returns 0, not EAGAIN, when nothing is queued (its zero
// timeout ends the wait before the O_NONBLOCK check), so a read of 0 bytes is not an end of
// file: a hung-up tty (USB adapter unplugged) shows as POLLHUP/POLLERR, a pty whose other
// side closed as EIO.
class FdStream final : public ByteStream {
 public:
  FdStream(UniqueFd fd, std::string description, std::uint32_t baud, UniqueFd keep_alive = {})
      : fd_(std::move(fd)),
        keep_alive_(std::move(keep_alive)),
        description_(std::move(description)),
        baud_(baud) {}

  [[nodiscard]] std::string describe() const override { return description_; }

 protected:
  Status do_write(std::span<const std::uint8_t> data) override {
    // The stream API has no write deadline; allow twice the wire time (10 bits a byte, 8N1)
    // plus one second for the driver before calling a stalled write a timeout.
    Duration budget = std::chrono::seconds{1};
    if (baud_ > 0)
      budget += nanoseconds{static_cast<std::int64_t>(data.size()) * 20 * 1'000'000'000LL / baud_};
    const TimePoint deadline = monotonic_now() + budget;
    std::size_t sent = 0;
    while (sent < data.size()) {
      const ssize_t n = ::write(fd_.get(), data.data() + sent, data.size() - sent);
      if (n > 0) {
        sent += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && errno != EAGAIN) return stream_errno("write to " + description_, errno);
      pollfd p{fd_.get(), POLLOUT, 0};
      const timespec ts = to_timespec(deadline - monotonic_now());
      const int r = ::ppoll(&p, 1, &ts, nullptr);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return errno_error("poll on " + description_, errno);
      if (r == 0)
        return make_error(ErrorKind::timeout, "write to " + description_ + " stalled after " +
                                                  std::to_string(sent) + " of " +
                                                  std::to_string(data.size()) + " bytes");
      if ((p.revents & (POLLHUP | POLLERR)) != 0 && (p.revents & POLLOUT) == 0)
        return make_error(ErrorKind::disconnected, description_ + " hung up during a write");
    }
    return {};
  }

  Result<std::size_t> do_read_some(std::span<std::uint8_t> buffer, TimePoint deadline) override {
    for (;;) {
      pollfd p{fd_.get(), POLLIN, 0};
      // A deadline in the past still polls once with a zero timeout: bytes already here
      // are returned rather than reported as a timeout.
      const timespec ts = to_timespec(deadline - monotonic_now());
      const int r = ::ppoll(&p, 1, &ts, nullptr);
      if (r < 0) {
        if (errno == EINTR) continue;  // the deadline is absolute: the next wait is shorter
        return errno_error("poll on " + description_, errno);
      }
      if (r == 0)
        return make_error(ErrorKind::timeout,
                          "no bytes from " + description_ + " before the deadline");
      if ((p.revents & POLLNVAL) != 0)
        return make_error(ErrorKind::io, description_ + " is not open (POLLNVAL)");
      // POLLHUP may arrive together with the last bytes: read first, report the hang-up
      // only when nothing is left.
      const ssize_t n = ::read(fd_.get(), buffer.data(), buffer.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0 && errno == EINTR) continue;
      if (n == 0 || errno == EAGAIN) {
        if ((p.revents & (POLLHUP | POLLERR)) != 0)
          return make_error(ErrorKind::disconnected, description_ + " hung up");
        continue;  // woken without data (another reader won the race, a flush): wait again
      }
      return stream_errno("read from " + description_, errno);
    }
  }

  Result<std::size_t> do_flush_input() override {
    int queued = 0;
    if (::ioctl(fd_.get(), FIONREAD, &queued) != 0) queued = 0;
    if (::tcflush(fd_.get(), TCIFLUSH) != 0)
      return errno_error("tcflush on " + description_, errno);
    // tcflush drops the line discipline's queue; drain what the driver pushed up meanwhile,
    // so no byte received before this call can be returned by a later read.
    std::size_t drained = 0;
    std::array<std::uint8_t, 256> sink{};
    for (;;) {
      const ssize_t n = ::read(fd_.get(), sink.data(), sink.size());
      if (n > 0) {
        drained += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      break;  // EAGAIN (empty), 0 (hang-up: the next read reports it) or an error (same)
    }
    return static_cast<std::size_t>(std::max(queued, 0)) + drained;
  }

 private:
  // EIO on a tty means the other side is gone (pty peer closed, USB adapter unplugged).
  static Error stream_errno(std::string what, int err) {
    if (err == EIO || err == ENODEV || err == ENXIO)
      return Error{ErrorKind::disconnected, err, std::move(what)};
    return errno_error(std::move(what), err);
  }

  UniqueFd fd_;
  UniqueFd keep_alive_;  // pty master: its own slave descriptor (see open_pty_master)
  std::string description_;
  std::uint32_t baud_;
};

Error open_errno(const std::string& path, int err) {
  switch (err) {
    case ENOENT:
      return Error{ErrorKind::not_found, err, "no serial port " + path};
    case EBUSY:
      return Error{ErrorKind::busy, err, "port in use: " + path + " (opened exclusively)"};
    case EACCES:
      return Error{ErrorKind::io, err,
                   "cannot open " + path + " (is the user in group dialout? see docs/udev.md)"};
    default:
      return errno_error("cannot open " + path, err);
  }
}

// The kernel name of a tty path after following symlinks (/dev/swarmloc/dxl -> ttyUSB0).
Result<std::string> tty_kernel_name(const std::string& tty_path) {
  std::error_code ec;
  const auto real = std::filesystem::canonical(tty_path, ec);
  if (ec) return Error{ErrorKind::not_found, ec.value(), "no such port " + tty_path};
  return real.filename().string();
}

Result<std::string> latency_timer_file(const std::string& tty_path, const std::string& sysfs_root) {
  SWARMLOC_TRY_ASSIGN(auto name, tty_kernel_name(tty_path));
  const std::string file = sysfs_root + "/bus/usb-serial/devices/" + name + "/latency_timer";
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    return make_error(ErrorKind::unsupported,
                      tty_path + " is not an FTDI (ftdi_sio) port: no " + file);
  return file;
}

// The USB device directory (the one holding bcdDevice) above an ftdi_sio tty in sysfs.
Result<std::filesystem::path> ftdi_usb_device_dir(const std::string& tty_path,
                                                  const std::string& sysfs_root) {
  SWARMLOC_TRY_ASSIGN(auto name, tty_kernel_name(tty_path));
  const std::filesystem::path port =
      std::filesystem::path(sysfs_root) / "bus/usb-serial/devices" / name;
  std::error_code ec;
  std::filesystem::path dir = std::filesystem::canonical(port, ec);
  if (ec)
    return make_error(ErrorKind::unsupported,
                      tty_path + " is not an FTDI (ftdi_sio) port: no " + port.string());
  for (int up = 0; up < 4 && dir.has_parent_path() && dir != dir.root_path(); ++up) {
    dir = dir.parent_path();
    if (std::filesystem::exists(dir / "bcdDevice", ec)) return dir;
  }
  return make_error(ErrorKind::unsupported, "no USB device (bcdDevice) above " + port.string());
}

std::optional<unsigned> read_number(const std::filesystem::path& file, int base) {
  std::ifstream in(file);
  std::string text;
  if (!in || !std::getline(in, text)) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const unsigned long v = std::strtoul(text.c_str(), &end, base);  // skips sysfs's "%2d" padding
  if (errno != 0 || end == text.c_str() || v > 0xFFFF) return std::nullopt;
  return static_cast<unsigned>(v);
}

// DIV_ROUND_CLOSEST for positive values.
std::uint64_t div_round_closest(std::uint64_t x, std::uint64_t d) {
  return (x + d / 2) / d;
}

// Divisor in eighths, clamped to the 17 bits the chips take
// (ftdi_232bm/2232h_baud_base_to_divisor).
std::uint32_t rate_from_eighths(std::uint64_t eighths_clock, std::uint32_t baud) {
  std::uint64_t divisor3 = div_round_closest(eighths_clock, baud);
  divisor3 = std::clamp<std::uint64_t>(divisor3, 1, 0x1FFFF);
  return static_cast<std::uint32_t>(div_round_closest(eighths_clock, divisor3));
}

}  // namespace

std::optional<FtdiChip> ftdi_chip_from_descriptor(std::uint16_t bcd_device, unsigned interfaces) {
  using enum FtdiBaudClock;
  if (interfaces > 1) {
    switch (bcd_device) {
      case 0x0700:
        return FtdiChip{"FT2232H", hi_speed_12mhz};
      case 0x0800:
        return FtdiChip{"FT4232H", hi_speed_12mhz};
      case 0x2800:
        return FtdiChip{"FT2233HP", hi_speed_12mhz};
      case 0x2900:
        return FtdiChip{"FT4233HP", hi_speed_12mhz};
      case 0x3000:
        return FtdiChip{"FT2232HP", hi_speed_12mhz};
      case 0x3100:
        return FtdiChip{"FT4232HP", hi_speed_12mhz};
      case 0x3600:
        return FtdiChip{"FT4232HA", hi_speed_12mhz};
      default:
        return FtdiChip{"FT2232C", bm_3mhz};
    }
  }
  if (bcd_device == 0x3200) return FtdiChip{"FT233HP", hi_speed_12mhz};
  if (bcd_device == 0x3300) return FtdiChip{"FT232HP", hi_speed_12mhz};
  if (bcd_device < 0x0400) return std::nullopt;  // SIO, FT232AM: other divisor rules
  if (bcd_device < 0x0600) return FtdiChip{"FT232B", bm_3mhz};
  if (bcd_device < 0x0900) return FtdiChip{"FT232R", bm_3mhz};
  if (bcd_device < 0x1000) return FtdiChip{"FT232H", hi_speed_12mhz};
  if (bcd_device < 0x2800) return FtdiChip{"FT-X", bm_3mhz};
  return std::nullopt;
}

std::uint32_t ftdi_wire_baud(FtdiBaudClock clock, std::uint32_t requested) noexcept {
  // 3 MHz and 12 MHz in eighths of a divisor: rate = clock * 8 / divisor3.
  constexpr std::uint64_t kBm =
      24'000'000;  // 48 MHz / (2 * baud) in ftdi_232bm_baud_base_to_divisor
  constexpr std::uint64_t kHs = 96'000'000;  // 8 * 120 MHz / (10 * baud) in ftdi_2232h_...
  if (requested == 0) return 0;
  if (clock == FtdiBaudClock::bm_3mhz) {
    if (requested > 3'000'000) requested = 9600;  // "Baud rate too high!": ftdi_sio uses 9600
    return rate_from_eighths(kBm, requested);
  }
  if (requested > 12'000'000) requested = 9600;
  if (requested < 1200) return rate_from_eighths(kBm, requested);  // the divide-by-2.5 path
  return rate_from_eighths(kHs, requested);
}

std::string FtdiBaud::describe() const {
  std::array<char, 96> buf{};
  std::snprintf(buf.data(), buf.size(), "%s divisor gives %u baud (%+.1f %%)", chip.name.c_str(),
                static_cast<unsigned>(wire), error() * 100.0);
  return buf.data();
}

Result<FtdiBaud> ftdi_baud(const std::string& tty_path, std::uint32_t requested,
                           const std::string& sysfs_root) {
  if (requested == 0) return make_error(ErrorKind::invalid_argument, "baud rate 0 for " + tty_path);
  SWARMLOC_TRY_ASSIGN(auto dir, ftdi_usb_device_dir(tty_path, sysfs_root));
  const auto bcd = read_number(dir / "bcdDevice", 16);
  const auto interfaces = read_number(dir / "bNumInterfaces", 10);
  if (!bcd || !interfaces)
    return make_error(ErrorKind::protocol,
                      "cannot read bcdDevice/bNumInterfaces in " + dir.string());
  auto chip = ftdi_chip_from_descriptor(static_cast<std::uint16_t>(*bcd), *interfaces);
  if (!chip) {
    std::array<char, 8> hex{};
    std::snprintf(hex.data(), hex.size(), "%04x", *bcd);
    return make_error(ErrorKind::unsupported, tty_path + ": FTDI chip with bcdDevice " +
                                                  hex.data() + " has no known divisor rules");
  }
  FtdiBaud b;
  b.chip = std::move(*chip);
  b.requested = requested;
  b.wire = ftdi_wire_baud(b.chip.clock, requested);
  return b;
}

bool is_standard_baud(std::uint32_t baud) noexcept {
  return standard_baud_code(baud).has_value();
}

Result<int> ftdi_latency_timer_ms(const std::string& tty_path, const std::string& sysfs_root) {
  SWARMLOC_TRY_ASSIGN(auto file, latency_timer_file(tty_path, sysfs_root));
  std::ifstream in(file);
  if (!in) return Error{ErrorKind::io, errno, "cannot read " + file};
  std::string text;
  std::getline(in, text);
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || errno != 0 || end == text.c_str() || (*end != '\0' && *end != '\n') ||
      v < 0 || v > 255)
    return make_error(ErrorKind::protocol,
                      file + " holds '" + text + "', not a latency in 0..255 ms");
  return static_cast<int>(v);
}

Result<int> ftdi_latency_timer_ms(const std::string& tty_path) {
  return ftdi_latency_timer_ms(tty_path, "/sys");
}

Status set_ftdi_latency_timer_ms(const std::string& tty_path, int latency_ms,
                                 const std::string& sysfs_root) {
  // The FT232H latency timer is one byte of milliseconds; 0 is not a usable setting.
  if (latency_ms < 1 || latency_ms > 255)
    return make_error(ErrorKind::invalid_argument,
                      "ftdi latency " + std::to_string(latency_ms) + " ms is outside 1..255");
  SWARMLOC_TRY_ASSIGN(auto file, latency_timer_file(tty_path, sysfs_root));
  UniqueFd fd{::open(file.c_str(), O_WRONLY | O_CLOEXEC | O_TRUNC)};
  if (!fd.valid()) {
    const int err = errno;
    if (err == EACCES)
      return Error{ErrorKind::io, err,
                   "cannot write " + file + " (needs root or the udev rule, see docs/udev.md)"};
    return errno_error("cannot open " + file, err);
  }
  const std::string text = std::to_string(latency_ms) + "\n";
  for (;;) {
    const ssize_t n = ::write(fd.get(), text.data(), text.size());
    if (n == static_cast<ssize_t>(text.size())) return {};
    if (n < 0 && errno == EINTR) continue;
    return errno_error("cannot write " + file, n < 0 ? errno : EIO);
  }
}

Status set_ftdi_latency_timer_ms(const std::string& tty_path, int latency_ms) {
  return set_ftdi_latency_timer_ms(tty_path, latency_ms, "/sys");
}

Result<std::unique_ptr<ByteStream>> open_serial_port(const std::string& path,
                                                     const SerialOptions& options) {
  if (path.empty()) return make_error(ErrorKind::invalid_argument, "serial port path is empty");
  if (options.baud == 0) return make_error(ErrorKind::invalid_argument, "baud rate 0 for " + path);
  if (options.ftdi_latency_ms && (*options.ftdi_latency_ms < 1 || *options.ftdi_latency_ms > 255))
    return make_error(ErrorKind::invalid_argument, "ftdi_latency_ms " +
                                                       std::to_string(*options.ftdi_latency_ms) +
                                                       " for " + path + " is outside 1..255");

  // O_NONBLOCK: neither wait for carrier on open nor block in read/write (ppoll waits).
  UniqueFd fd{::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC)};
  if (!fd.valid()) return open_errno(path, errno);
  if (!::isatty(fd.get()))
    return make_error(ErrorKind::unsupported, path + " is not a terminal (serial port or pty)");

  if (options.exclusive) {
    // flock catches a second swarmloc even when run as root (TIOCEXCL does not stop
    // CAP_SYS_ADMIN); TIOCEXCL also keeps out other programs that do not flock.
    if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      if (err == EWOULDBLOCK)
        return Error{ErrorKind::busy, err, "port in use: " + path + " is held by another process"};
      return errno_error("flock on " + path, err);
    }
    if (::ioctl(fd.get(), TIOCEXCL) != 0) return errno_error("TIOCEXCL on " + path, errno);
  }

  termios t{};
  if (::tcgetattr(fd.get(), &t) != 0) return errno_error("tcgetattr on " + path, errno);
  ::cfmakeraw(&t);  // no echo, no canonical mode, no CR/LF mapping, no signals, 8 bits
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS | HUPCL);
  t.c_cflag |= CS8 | CLOCAL | CREAD;  // 8N1, ignore modem lines, enable the receiver
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  const auto code = standard_baud_code(options.baud);
  // Off-table rates start from B38400 and are then replaced through termios2 BOTHER.
  const speed_t initial = code.value_or(B38400);
  if (::cfsetispeed(&t, initial) != 0 || ::cfsetospeed(&t, initial) != 0)
    return errno_error("cfsetspeed for " + path, errno);
  if (::tcsetattr(fd.get(), TCSANOW, &t) != 0) return errno_error("tcsetattr on " + path, errno);
  if (!code) {
    if (const int err = detail::set_custom_baud(fd.get(), options.baud); err != 0)
      return Error{ErrorKind::unsupported, err,
                   path + " refused " + std::to_string(options.baud) + " baud (termios2 BOTHER)"};
  }
  // tcsetattr succeeds when any part of the request was applied: read back what the driver
  // really set. A UART divisor may round the rate; more than 2 % off breaks 8N1 framing.
  std::uint32_t actual = 0;
  if (const int err = detail::read_line_speed(fd.get(), actual); err != 0)
    return errno_error("TCGETS2 on " + path, err);
  const double off = std::abs(double(actual) - double(options.baud)) / double(options.baud);
  if (off > 0.02)
    return make_error(ErrorKind::unsupported, path + " runs at " + std::to_string(actual) +
                                                  " baud instead of the requested " +
                                                  std::to_string(options.baud));
  if (options.ftdi_latency_ms)
    SWARMLOC_TRY(set_ftdi_latency_timer_ms(path, *options.ftdi_latency_ms));
  // Whatever arrived before we configured the line belongs to nobody.
  if (::tcflush(fd.get(), TCIOFLUSH) != 0) return errno_error("tcflush on " + path, errno);

  std::string description = "serial " + path + " at " + std::to_string(actual) + " baud";
  if (!code) description += " (BOTHER)";
  // ftdi_sio wrote the requested rate back: the divisor's rounding is only seen by computing it.
  if (auto ftdi = ftdi_baud(path, actual); ftdi.ok()) {
    description += ", " + ftdi->describe();
    if (ftdi->off())
      description += " WARNING: more than 2 % from the requested rate, 8N1 framing may fail";
  }
  return std::unique_ptr<ByteStream>(
      std::make_unique<FdStream>(std::move(fd), std::move(description), actual));
}

Result<PtyPair> open_pty_master() {
  UniqueFd master{::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC)};
  if (!master.valid()) return errno_error("posix_openpt", errno);
  if (::grantpt(master.get()) != 0) return errno_error("grantpt", errno);
  if (::unlockpt(master.get()) != 0) return errno_error("unlockpt", errno);
  std::array<char, 128> name{};
  if (const int err = ::ptsname_r(master.get(), name.data(), name.size()); err != 0)
    return errno_error("ptsname_r", err);
  std::string slave_path{name.data()};

  const int flags = ::fcntl(master.get(), F_GETFL);
  if (flags < 0 || ::fcntl(master.get(), F_SETFL, flags | O_NONBLOCK) != 0)
    return errno_error("O_NONBLOCK on the pty master", errno);
  // Termios calls on a master act on the slave's line discipline: raw from the start, so
  // no byte is echoed or translated even before the client configures the slave.
  termios t{};
  if (::tcgetattr(master.get(), &t) != 0) return errno_error("tcgetattr on the pty master", errno);
  ::cfmakeraw(&t);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::tcsetattr(master.get(), TCSANOW, &t) != 0)
    return errno_error("tcsetattr on the pty master", errno);
  // Without an open slave a master read fails with EIO; holding one keeps the simulator's
  // side usable before the client opens and across a client's reconnect.
  UniqueFd keep{::open(slave_path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC)};
  if (!keep.valid()) return errno_error("cannot open pty slave " + slave_path, errno);

  PtyPair pair;
  const int master_fd = master.get();
  pair.slave_baud = [master_fd] {
    std::uint32_t baud = 0;
    return detail::read_line_speed(master_fd, baud) == 0 ? baud : 0U;
  };
  pair.master = std::make_unique<FdStream>(std::move(master), "pty master of " + slave_path, 0,
                                           std::move(keep));
  pair.slave_path = std::move(slave_path);
  return pair;
}

}  // namespace swarmloc::hal::sys
