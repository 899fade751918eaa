// Bytes as hex for messages and logs: one spelling across the HAL and the drivers.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace swarmloc::hal {

// "62": two lower-case digits, no prefix (bus logs: "W 62 [00 04] P").
[[nodiscard]] inline std::string hex_digits(std::uint8_t v) {
  constexpr char kDigits[] = "0123456789abcdef";
  return {kDigits[v >> 4U], kDigits[v & 0x0fU]};
}

// "0x62": addresses, registers, command and status bytes in messages.
[[nodiscard]] inline std::string hex_byte(std::uint8_t v) {
  return "0x" + hex_digits(v);
}

// "[00 04]": a transfer's bytes, as bus logs and traces print them.
[[nodiscard]] inline std::string hex_list(std::span<const std::uint8_t> bytes) {
  std::string s = "[";
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i) s += ' ';
    s += hex_digits(bytes[i]);
  }
  return s + "]";
}

}  // namespace swarmloc::hal
