// i2c-dev backend. The kernel ABI is in linux/i2c-dev.h and linux/i2c.h.
#include "swarmloc/hal/linux/i2c_dev.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <utility>
#include <vector>

#include "swarmloc/hal/hex.hpp"
#include "unique_fd.hpp"

namespace swarmloc::hal::sys {

static_assert(kI2cFuncI2c == I2C_FUNC_I2C);
static_assert(kI2cFuncNoStart == I2C_FUNC_NOSTART);
static_assert(kI2cFuncSmbusQuick == I2C_FUNC_SMBUS_QUICK);
static_assert(kI2cDevMaxMessageBytes == 8192);

namespace {

class KernelI2cDev final : public I2cDevKernel {
 public:
  KernelI2cDev(UniqueFd fd, std::string path) : fd_(std::move(fd)), path_(std::move(path)) {}

  Result<unsigned long> functionality() override {
    unsigned long funcs = 0;
    if (::ioctl(fd_.get(), I2C_FUNCS, &funcs) != 0) {
      const int err = errno;
      if (err == ENOTTY || err == EINVAL)
        return Error{ErrorKind::unsupported, err, path_ + " is not an i2c-dev node (I2C_FUNCS)"};
      return errno_error("I2C_FUNCS on " + path_, err);
    }
    return funcs;
  }

  Status rdwr(std::span<const I2cMessage> messages) override {
    std::vector<i2c_msg> msgs;
    msgs.reserve(messages.size());
    for (const auto& m : messages) {
      i2c_msg k{};
      k.addr = m.addr7;
      k.flags = m.read ? I2C_M_RD : 0;
      k.len = static_cast<__u16>(m.data.size());
      k.buf = m.data.data();
      msgs.push_back(k);
    }
    i2c_rdwr_ioctl_data data{msgs.data(), static_cast<__u32>(msgs.size())};
    for (;;) {
      const int r = ::ioctl(fd_.get(), I2C_RDWR, &data);
      if (r == static_cast<int>(msgs.size())) return {};
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return errno_error("I2C_RDWR", errno);
      // The kernel returns how many messages completed; anything less is a failed transfer.
      return make_error(ErrorKind::io, "I2C_RDWR completed " + std::to_string(r) + " of " +
                                           std::to_string(msgs.size()) + " messages");
    }
  }

  [[nodiscard]] std::string path() const override { return path_; }

 private:
  UniqueFd fd_;
  std::string path_;
};

class I2cDevBus final : public I2cBus {
 public:
  I2cDevBus(std::unique_ptr<I2cDevKernel> kernel, unsigned long funcs)
      : kernel_(std::move(kernel)), funcs_(funcs) {}

  Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                  std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) override {
    // 0x00-0x02 and 0x78-0x7f are reserved (general call, CBUS, HS-mode, 10-bit prefix).
    if (addr7 < 0x03 || addr7 > 0x77)
      return make_error(
          ErrorKind::invalid_argument,
          "I2C address " + hex_byte(addr7) + " on " + kernel_->path() + " is outside 0x03..0x77");
    if (write.size() > kI2cDevMaxMessageBytes || read.size() > kI2cDevMaxMessageBytes)
      return make_error(ErrorKind::invalid_argument,
                        "I2C message to " + hex_byte(addr7) + " longer than " +
                            std::to_string(kI2cDevMaxMessageBytes) + " bytes (i2c-dev limit)");
    if (write.empty() && read.empty() && (funcs_ & kI2cFuncSmbusQuick) == 0)
      return make_error(ErrorKind::unsupported,
                        kernel_->path() + " cannot send an empty (address-only) message");
    // i2c-dev has no per-transfer timeout (see i2c_dev.hpp): the adapter driver bounds the
    // transfer, and `timeout` is the caller's deadline, checked here only for sense.
    if (timeout <= Duration::zero())
      return make_error(ErrorKind::invalid_argument, "I2C timeout must be positive");

    // struct i2c_msg wants a mutable buffer even for writes; the kernel only reads it.
    write_copy_.assign(write.begin(), write.end());
    Status r = run(addr7, read, framing);
    if (!r) {
      std::fill(read.begin(), read.end(), std::uint8_t{0});  // never looks like valid data
      return std::move(r).error().with_context(describe() + ": " +
                                               what(addr7, write.size(), read.size(), framing));
    }
    return {};
  }

  [[nodiscard]] std::string describe() const override { return "i2c-dev " + kernel_->path(); }

 private:
  Status run(std::uint8_t addr7, std::span<std::uint8_t> read, I2cFraming framing) {
    const I2cMessage w{addr7, false, write_copy_};
    const I2cMessage rd{addr7, true, read};
    if (write_copy_.empty() || read.empty()) {  // one message; both empty: address-only probe
      const std::array<I2cMessage, 1> one{read.empty() ? w : rd};
      return kernel_->rdwr(one);
    }
    if (framing == I2cFraming::repeated_start) {
      const std::array<I2cMessage, 2> both{w, rd};
      return kernel_->rdwr(both);
    }
    // Two transactions: each I2C_RDWR ends in a STOP.
    const std::array<I2cMessage, 1> first{w};
    SWARMLOC_TRY(kernel_->rdwr(first));
    const std::array<I2cMessage, 1> second{rd};
    return kernel_->rdwr(second);
  }

  static std::string what(std::uint8_t addr7, std::size_t w, std::size_t r, I2cFraming framing) {
    std::string s = "transfer to " + hex_byte(addr7) + " (write " + std::to_string(w) + ", read " +
                    std::to_string(r);
    if (w > 0 && r > 0)
      s += framing == I2cFraming::stop_between ? ", stop between" : ", repeated start";
    return s + ")";
  }

  std::unique_ptr<I2cDevKernel> kernel_;
  unsigned long funcs_;
  std::vector<std::uint8_t> write_copy_;
};

}  // namespace

Result<std::unique_ptr<I2cBus>> make_i2c_dev_bus(std::unique_ptr<I2cDevKernel> kernel) {
  if (!kernel) return make_error(ErrorKind::invalid_argument, "no i2c-dev kernel interface");
  SWARMLOC_TRY_ASSIGN(auto funcs, kernel->functionality());
  if ((funcs & kI2cFuncI2c) == 0)
    return make_error(
        ErrorKind::unsupported,
        kernel->path() + " is an SMBus-only adapter: no plain I2C (I2C_RDWR) transfers");
  return std::unique_ptr<I2cBus>(std::make_unique<I2cDevBus>(std::move(kernel), funcs));
}

Result<std::unique_ptr<I2cBus>> open_i2c_dev(const std::string& path) {
  if (path.empty()) return make_error(ErrorKind::invalid_argument, "i2c-dev path is empty");
  UniqueFd fd{::open(path.c_str(), O_RDWR | O_CLOEXEC)};
  if (!fd.valid()) {
    const int err = errno;
    if (err == ENOENT)
      return Error{ErrorKind::not_found, err,
                   "no I2C bus " + path + " (is the i2c-dev module loaded? modprobe i2c-dev)"};
    if (err == EACCES)
      return Error{ErrorKind::io, err,
                   "cannot open " + path + " (is the user in group i2c? see docs/udev.md)"};
    return errno_error("cannot open " + path, err);
  }
  return make_i2c_dev_bus(std::make_unique<KernelI2cDev>(std::move(fd), path));
}

}  // namespace swarmloc::hal::sys
