// termios2 access; see termios2.hpp for why this file must not include <termios.h>.
#include "termios2.hpp"

#include <asm/termbits.h>
#include <sys/ioctl.h>

#include <cerrno>

namespace swarmloc::hal::sys::detail {

int set_custom_baud(int fd, std::uint32_t baud) {
  termios2 t{};
  if (::ioctl(fd, TCGETS2, &t) != 0) return errno;
  // CBAUD | CIBAUD cleared, then BOTHER for both directions: the rate is taken from
  // c_ispeed / c_ospeed instead of a Bxxx code (tty_termios_baud_rate in the kernel).
  t.c_cflag &= ~static_cast<tcflag_t>(CBAUD | (CBAUD << IBSHIFT));
  t.c_cflag |= BOTHER | (BOTHER << IBSHIFT);
  t.c_ispeed = baud;
  t.c_ospeed = baud;
  if (::ioctl(fd, TCSETS2, &t) != 0) return errno;
  return 0;
}

int read_line_speed(int fd, std::uint32_t& baud) {
  termios2 t{};
  if (::ioctl(fd, TCGETS2, &t) != 0) return errno;
  baud = t.c_ospeed;
  return 0;
}

}  // namespace swarmloc::hal::sys::detail
