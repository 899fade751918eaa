#include "swarmloc/hal/result.hpp"

#include <cerrno>
#include <cstring>

namespace swarmloc::hal {

std::string_view to_string(ErrorKind kind) noexcept {
  switch (kind) {
    case ErrorKind::timeout:
      return "timeout";
    case ErrorKind::nack:
      return "nack";
    case ErrorKind::crc:
      return "crc";
    case ErrorKind::disconnected:
      return "disconnected";
    case ErrorKind::busy:
      return "busy";
    case ErrorKind::invalid_argument:
      return "invalid_argument";
    case ErrorKind::io:
      return "io";
    case ErrorKind::protocol:
      return "protocol";
    case ErrorKind::not_found:
      return "not_found";
    case ErrorKind::unsupported:
      return "unsupported";
  }
  return "unknown";
}

std::string Error::describe() const {
  std::string s{to_string(kind)};
  s += ": ";
  s += message;
  if (sys_errno != 0) {
    s += ": ";
    s += std::strerror(sys_errno);
  }
  return s;
}

Error& Error::with_context(std::string_view context) & {
  std::string prefixed;
  prefixed.reserve(context.size() + 2 + message.size());
  prefixed.append(context);
  if (!message.empty()) {
    prefixed += ": ";
    prefixed += message;
  }
  message = std::move(prefixed);
  return *this;
}

Error make_error(ErrorKind kind, std::string message) {
  return Error{kind, 0, std::move(message)};
}

Error errno_error(std::string what, int err) {
  ErrorKind kind = ErrorKind::io;
  switch (err) {
    case ETIMEDOUT:
      kind = ErrorKind::timeout;
      break;
    case ENODEV:
    case EPIPE:
    case ESHUTDOWN:
      kind = ErrorKind::disconnected;
      break;
    // i2c-dev adapters report an unacknowledged address as ENXIO or EREMOTEIO.
    case ENXIO:
    case EREMOTEIO:
      kind = ErrorKind::nack;
      break;
    case EBUSY:
    case EAGAIN:
      kind = ErrorKind::busy;
      break;
    case ENOENT:
      kind = ErrorKind::not_found;
      break;
    case EINVAL:
    case ERANGE:
      kind = ErrorKind::invalid_argument;
      break;
    case EOPNOTSUPP:
    case ENOTTY:
      kind = ErrorKind::unsupported;
      break;
    default:
      break;
  }
  return Error{kind, err, std::move(what)};
}

}  // namespace swarmloc::hal
