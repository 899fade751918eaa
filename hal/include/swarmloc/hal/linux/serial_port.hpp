// termios serial port backend of ByteStream (U2D2 / FTDI ttyUSB, ttyACM) and pseudo-terminals
// for simulators: the XL430 simulator sits on the master side of a pty and the real driver
// opens the slave with open_serial_port, so the termios code is tested byte for byte.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "swarmloc/hal/byte_stream.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal::sys {

struct SerialOptions {
  std::uint32_t baud = 57600;  // any rate: standard Bxxx, else termios2 BOTHER
  bool exclusive = true;       // TIOCEXCL + flock(LOCK_EX|LOCK_NB): 2nd user -> busy "port in use"
  std::optional<int> ftdi_latency_ms;  // set the ftdi_sio latency timer via sysfs when given
};

// Opens `path` raw 8N1 (no flow control, no line processing, no modem control) at
// options.baud. Errors: not_found (no such port), busy "port in use" (another swarmloc or a
// second open while exclusive), unsupported (not a tty, or the driver refused the baud rate,
// or ftdi_latency_ms on a port that is not ftdi_sio), io with errno otherwise (EACCES: not in
// group dialout). On an FTDI port the description names the rate the chip's divisor really
// gives, with a warning when it is more than 2 % from the requested one (ftdi_baud).
Result<std::unique_ptr<ByteStream>> open_serial_port(const std::string& path,
                                                     const SerialOptions& options = {});

// The ftdi_sio latency timer of a tty (/sys/bus/usb-serial/devices/ttyUSBn/latency_timer),
// not_found/unsupported when the port is not an FTDI port.
Result<int> ftdi_latency_timer_ms(const std::string& tty_path);
// Sets it (1..255 ms; the U2D2 wants 1, the kernel default is 16). Needs write access to sysfs
// (root, or the udev rule in udev/ which sets it at plug-in).
Status set_ftdi_latency_timer_ms(const std::string& tty_path, int latency_ms);

// The same two with the sysfs mount point given (tests build a fake tree; chroots).
// `tty_path` is resolved through symlinks (/dev/swarmloc/dxl -> /dev/ttyUSB0) to its name.
Result<int> ftdi_latency_timer_ms(const std::string& tty_path, const std::string& sysfs_root);
Status set_ftdi_latency_timer_ms(const std::string& tty_path, int latency_ms,
                                 const std::string& sysfs_root);

// ---- FTDI baud generators (drivers/usb/serial/ftdi_sio.c, get_ftdi_divisor). The rate on
// the wire is a base clock divided by n + {0, 1/8, ..., 7/8}; ftdi_sio programs the nearest
// divisor and writes the *requested* rate back into termios, so a TCGETS2 read-back never
// shows the rounding. These compute it from the divisor rules instead. ----
enum class FtdiBaudClock : std::uint8_t {
  bm_3mhz,         // FT232B/FT232R/FT2232C/FT-X: 48 MHz / 16, at most 3 Mbaud
  hi_speed_12mhz,  // FT232H/FT2232H/FT4232H (and -HP): 120 MHz / 10 from 1200 baud, 12 Mbaud max
};
struct FtdiChip {
  std::string name;  // "FT232H"
  FtdiBaudClock clock = FtdiBaudClock::bm_3mhz;
};
// The chip ftdi_sio sees in a USB device descriptor (ftdi_determine_type: bcdDevice, and
// bNumInterfaces for the multi-port chips); nullopt for the SIO and FT232AM (other rules).
std::optional<FtdiChip> ftdi_chip_from_descriptor(std::uint16_t bcd_device, unsigned interfaces);
// The rate the chip really produces when ftdi_sio is asked for `requested`. A rate above the
// chip's maximum makes ftdi_sio fall back to 9600 baud, which this returns as well.
std::uint32_t ftdi_wire_baud(FtdiBaudClock clock, std::uint32_t requested) noexcept;

struct FtdiBaud {
  FtdiChip chip;
  std::uint32_t requested = 0;
  std::uint32_t wire = 0;  // what the divisor gives
  [[nodiscard]] double error() const {
    return (double(wire) - double(requested)) / double(requested);
  }
  // More than 2 % off: 8N1 framing starts to fail (half a bit over ten bits, both ends' error).
  [[nodiscard]] bool off() const { return error() > 0.02 || error() < -0.02; }
  [[nodiscard]] std::string describe() const;  // "FT232H divisor gives 4571429 baud (+1.6 %)"
};
// For an ftdi_sio tty: its chip (from the USB device's sysfs bcdDevice/bNumInterfaces) and the
// wire rate for `requested`. unsupported when the port is not ftdi_sio or the chip unknown.
Result<FtdiBaud> ftdi_baud(const std::string& tty_path, std::uint32_t requested,
                           const std::string& sysfs_root = "/sys");

// True when glibc's termios has a Bxxx constant for `baud` (set with cfsetspeed); other rates
// (250000, 4.5 Mbit/s, ...) go through termios2 BOTHER. Either way open_serial_port reads the
// rate back and fails when the driver set something else.
[[nodiscard]] bool is_standard_baud(std::uint32_t baud) noexcept;

struct PtyPair {
  std::unique_ptr<ByteStream> master;
  std::string slave_path;
  // The line speed the slave's client set (0 if unreadable). Linux applies termios requests
  // on a pty master to the slave's tty (tty_mode_ioctl's real_tty), so the simulator on the
  // master sees the baud rate the driver chose. Valid while `master` lives.
  std::function<std::uint32_t()> slave_baud;
};
// A pseudo-terminal: the master side as a ByteStream (for simulators), the slave path to
// open with open_serial_port (raw mode set on the master so bytes pass untouched).
// The master keeps one slave descriptor open of its own so that the simulator neither sees a
// hang-up before the client opens the slave nor between a client's close and reopen; the
// client side (the slave opened with open_serial_port) sees `disconnected` once the master
// is destroyed, like a serial adapter being unplugged.
Result<PtyPair> open_pty_master();

}  // namespace swarmloc::hal::sys
