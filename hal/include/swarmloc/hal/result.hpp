// Errors as values: every HAL and device call returns a Result.
#pragma once

#include <cassert>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace swarmloc::hal {

enum class ErrorKind : std::uint8_t {
  timeout,           // no (complete) answer before the deadline
  nack,              // an I2C address or data byte was not acknowledged
  crc,               // a checksum did not match
  disconnected,      // the device went away (EOF, hang-up, ENODEV)
  busy,              // the device or port is in use or still working
  invalid_argument,  // the caller asked for something impossible
  io,                // any other operating-system error (see sys_errno)
  protocol,          // the peer answered something that does not follow its protocol
  not_found,         // no such device, file, register or name
  unsupported,       // the backend or device cannot do this
};

std::string_view to_string(ErrorKind kind) noexcept;

struct Error {
  ErrorKind kind = ErrorKind::io;
  int sys_errno = 0;  // errno when the error came from a system call, else 0
  std::string message;

  // "timeout: no reply from ID 3 within 4 ms" (+ ": <strerror>" when sys_errno is set).
  [[nodiscard]] std::string describe() const;

  // The same error seen from the caller: the message becomes "<context>: <message>"; kind and
  // sys_errno are kept, so a caller up the stack still classifies it and describe() still
  // names the system error. On an lvalue this edits the error in place; on a const lvalue it
  // returns an edited copy.
  Error& with_context(std::string_view context) &;
  [[nodiscard]] Error&& with_context(std::string_view context) && {
    return std::move(with_context(context));
  }
  [[nodiscard]] Error with_context(std::string_view context) const& {
    Error copy = *this;
    return std::move(copy.with_context(context));
  }
};

[[nodiscard]] Error make_error(ErrorKind kind, std::string message);
// An Error from errno (or the given errno): kind is derived (ENODEV/EIO on hang-up ->
// disconnected, EBUSY -> busy, ETIMEDOUT -> timeout, ENXIO/EREMOTEIO -> nack, ...).
[[nodiscard]] Error errno_error(std::string what, int err);

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const& {
    assert(!ok());
    return std::get<1>(v_);
  }
  Error&& error() && {
    assert(!ok());
    return std::get<1>(std::move(v_));
  }

  template <class U>
  T value_or(U&& fallback) const& {
    return ok() ? std::get<0>(v_) : static_cast<T>(std::forward<U>(fallback));
  }

  // An error gets "<context>: " in front of its message (Error::with_context); a value is
  // passed on untouched (moved).
  [[nodiscard]] Result with_context(std::string_view context) && {
    if (!ok()) std::get<1>(v_).with_context(context);
    return std::move(*this);
  }

 private:
  std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const noexcept { return !error_.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
  const Error& error() const& {
    assert(!ok());
    return *error_;
  }
  Error&& error() && {
    assert(!ok());
    return std::move(*error_);
  }

  [[nodiscard]] Result with_context(std::string_view context) && {
    if (error_) error_->with_context(context);
    return std::move(*this);
  }

 private:
  std::optional<Error> error_;
};

using Status = Result<void>;

}  // namespace swarmloc::hal

// Propagation (docs/architecture.md, "Errors"): both macros evaluate expr once, into a
// temporary, and return its Error from the enclosing function when it failed. Add context with
// Result::with_context inside expr: SWARMLOC_TRY(servo.probe().with_context("servo")).
//
// SWARMLOC_TRY(expr): expr returns any Result; its value, if any, is dropped.
#define SWARMLOC_TRY(expr)                                    \
  do {                                                        \
    if (auto swarmloc_try_r_ = (expr); !swarmloc_try_r_.ok()) \
      return std::move(swarmloc_try_r_).error();              \
  } while (0)

// SWARMLOC_TRY_ASSIGN(decl_or_lvalue, expr): expr returns Result<T>; on success its value is
// moved (never copied) into `auto v`, `const Type v` or an existing lvalue. A statement, not an
// expression: it cannot stand alone as the body of an unbraced if/else.
#define SWARMLOC_TRY_ASSIGN(var, expr) \
  SWARMLOC_TRY_ASSIGN_IMPL_(SWARMLOC_TRY_CAT_(swarmloc_try_v_, __COUNTER__), var, expr)
#define SWARMLOC_TRY_CAT_(a, b) SWARMLOC_TRY_CAT2_(a, b)
#define SWARMLOC_TRY_CAT2_(a, b) a##b
#define SWARMLOC_TRY_ASSIGN_IMPL_(tmp, var, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return std::move(tmp).error();   \
  var = std::move(tmp).value()
