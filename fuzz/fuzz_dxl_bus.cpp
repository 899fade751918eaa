// Dynamixel bus master (Ping, Read, Sync Read, Fast Sync Read, Bulk Read) against a "servo"
// whose replies are the fuzzer's bytes: a babbling, corrupt or hostile device on the wire.
// The stream hands out the input in chunks the input chooses and, once it is used up, times
// out by moving a manual clock to the deadline, so every transaction ends.
// Invariants: nothing crashes or hangs; a reply reported ok carries exactly the bytes asked
// for and comes from the ID asked; a group read answers every requested ID once, in order.
#include <algorithm>
#include <vector>

#include "fuzz_input.hpp"
#include "swarmloc/dynamixel/bus.hpp"

using namespace swarmloc;

namespace {

class FuzzStream final : public hal::ByteStream {
 public:
  FuzzStream(fuzz::Input& in, hal::ManualClock& clock) : in_(in), clock_(clock) {}
  [[nodiscard]] std::string describe() const override { return "fuzz-stream"; }

 protected:
  hal::Status do_write(std::span<const std::uint8_t>) override { return {}; }
  hal::Result<std::size_t> do_read_some(std::span<std::uint8_t> buffer,
                                        hal::TimePoint deadline) override {
    if (in_.empty() || buffer.empty()) {
      clock_.advance_to(deadline);
      return hal::make_error(hal::ErrorKind::timeout, "fuzz-stream: input used up");
    }
    const std::size_t want = std::min<std::size_t>(buffer.size(), 1 + in_.byte() % 64);
    const auto chunk = in_.take(want);
    std::copy(chunk.begin(), chunk.end(), buffer.begin());
    clock_.advance(std::chrono::microseconds{100});  // the bytes took time on the wire
    if (chunk.empty()) {
      clock_.advance_to(deadline);
      return hal::make_error(hal::ErrorKind::timeout, "fuzz-stream: input used up");
    }
    return chunk.size();
  }
  hal::Result<std::size_t> do_flush_input() override { return std::size_t{0}; }

 private:
  fuzz::Input& in_;
  hal::ManualClock& clock_;
};

void check_reply(const hal::Result<dxl::Reply>& r, std::uint8_t id, std::size_t length) {
  if (!r || !r->ok()) return;
  SWARMLOC_FUZZ_CHECK(r->id == id);
  SWARMLOC_FUZZ_CHECK(r->data.size() == length);
}

void check_group(const hal::Result<std::vector<dxl::IdResult>>& r,
                 std::span<const std::uint8_t> ids, std::span<const std::size_t> lengths) {
  if (!r) return;
  SWARMLOC_FUZZ_CHECK(r->size() == ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    SWARMLOC_FUZZ_CHECK((*r)[i].id == ids[i]);
    check_reply((*r)[i].reply, ids[i], lengths[i]);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  hal::ManualClock clock;
  FuzzStream stream(in, clock);
  dxl::BusOptions options;
  options.baud = 1'000'000;
  options.retries = in.byte() % 3;
  options.status_return_level = 2;
  dxl::Bus bus(stream, clock, options);

  const std::uint8_t ids[] = {1, 2, 3};
  while (!in.empty()) {
    const std::uint8_t op = in.byte();
    const std::uint8_t id = static_cast<std::uint8_t>(1 + op % 3);
    const std::uint16_t length = static_cast<std::uint16_t>(1 + in.byte() % 8);
    switch (op >> 5) {
      case 0: {
        auto p = bus.ping(id);
        if (p) SWARMLOC_FUZZ_CHECK(p->id == id);
        break;
      }
      case 1:
        check_reply(bus.read(id, 132, length), id, length);
        break;
      case 2: {
        const std::size_t lengths[] = {length, length, length};
        check_group(bus.sync_read(132, length, ids), ids, lengths);
        break;
      }
      case 3: {
        const std::size_t lengths[] = {length, length, length};
        check_group(bus.fast_sync_read(132, length, ids), ids, lengths);
        break;
      }
      case 4: {
        const dxl::BulkReadItem items[] = {{1, 132, length}, {2, 126, 2}, {3, 146, 1}};
        const std::size_t lengths[] = {length, 2, 1};
        check_group(bus.bulk_read(items), ids, lengths);
        break;
      }
      case 5: {
        const std::uint8_t value[] = {0x00, 0x02, 0x00, 0x00};
        check_reply(bus.write(id, 116, value), id, 0);
        break;
      }
      case 6:
        (void)bus.scan(3);
        break;
      default:
        check_reply(bus.read(dxl::kBroadcastId, 132, length), dxl::kBroadcastId, length);
        break;
    }
  }
  return 0;
}
