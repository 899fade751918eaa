#include "swarmloc/hal/byte_stream.hpp"

namespace swarmloc::hal {

Status ByteStream::write(std::span<const std::uint8_t> data) {
  if (data.empty()) return {};
  auto r = do_write(data);
  if (r) {
    stats_.bytes_written += data.size();
    if (trace_) trace_(TraceDirection::tx, data);
  }
  return r;
}

Result<std::size_t> ByteStream::read_some(std::span<std::uint8_t> buffer, TimePoint deadline) {
  if (buffer.empty())
    return make_error(ErrorKind::invalid_argument, "read_some into an empty buffer");
  auto r = do_read_some(buffer, deadline);
  if (r) {
    stats_.bytes_read += *r;
    if (trace_) trace_(TraceDirection::rx, buffer.first(*r));
  } else if (r.error().kind == ErrorKind::timeout) {
    ++stats_.read_timeouts;
  }
  return r;
}

Status ByteStream::flush_input() {
  SWARMLOC_TRY_ASSIGN(const auto flushed, do_flush_input());
  stats_.flushed_bytes += flushed;
  return {};
}

}  // namespace swarmloc::hal
