// Private to hal/linux: the termios2 (BOTHER) calls live in their own translation unit because
// the kernel's <asm/termbits.h> and glibc's <termios.h> define the same names differently.
#pragma once

#include <cstdint>

namespace swarmloc::hal::sys::detail {

// Sets an arbitrary line speed (both directions) with TCGETS2/TCSETS2 + BOTHER.
// Returns 0 or the errno of the failing ioctl.
int set_custom_baud(int fd, std::uint32_t baud);
// The output line speed the driver actually stored (c_ospeed of TCGETS2), 0 or errno.
int read_line_speed(int fd, std::uint32_t& baud);

}  // namespace swarmloc::hal::sys::detail
