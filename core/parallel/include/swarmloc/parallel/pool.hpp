// parallel::Pool: fork-join over [0, n) on a fixed set of threads, one loop at a time.
//
// for_each(n, fn) cuts [0, n) into kChunks contiguous chunks (fewer when n is smaller), fixed by
// n alone, and calls fn(begin, end) once per chunk: the calling thread and the workers take
// chunks until none is left, and the call returns when every chunk is done. Where the chunks
// write disjoint data and read nothing another chunk writes, the result is the same for any
// thread count, the serial one included (a Pool of 1 thread, or no Pool, runs the chunks in
// order on the caller).
//
// One loop at a time: for_each is not reentrant and a Pool is used from one thread (the
// simulator's stepping thread). An exception thrown by fn is rethrown on the caller once the
// loop is over (the first one; other chunks still run).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace swarmloc::parallel {

class Pool {
 public:
  // Chunks per loop: enough for the threads to even out uneven chunks, few enough that the
  // hand-over stays small beside a chunk's work.
  static constexpr std::size_t kChunks = 16;

  using Body = std::function<void(std::size_t begin, std::size_t end)>;

  // `threads` counts the caller: threads − 1 workers are started (none for 0 or 1, at most
  // kChunks − 1).
  explicit Pool(int threads);
  ~Pool();
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  [[nodiscard]] int threads() const noexcept { return static_cast<int>(workers_.size()) + 1; }

  void for_each(std::size_t n, const Body& fn);

  // The chunk bounds for_each uses: chunk c of [0, n) is [bound(n, c), bound(n, c + 1)).
  [[nodiscard]] static std::size_t chunks(std::size_t n) noexcept;
  [[nodiscard]] static std::size_t bound(std::size_t n, std::size_t c) noexcept;

 private:
  void work();
  // Takes and runs chunks of the current loop until none is left.
  void run_chunks(std::unique_lock<std::mutex>& lock);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const Body* body_ = nullptr;
  std::size_t n_ = 0, next_ = 0, total_ = 0, finished_ = 0;
  std::uint64_t generation_ = 0;
  std::exception_ptr error_;
  bool stopping_ = false;
};

// pool ? pool->for_each(n, fn) : fn over the same chunks in order on the caller.
void for_each(Pool* pool, std::size_t n, const Pool::Body& fn);

}  // namespace swarmloc::parallel
