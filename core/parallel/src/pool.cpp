#include "swarmloc/parallel/pool.hpp"

#include <algorithm>
#include <utility>

namespace swarmloc::parallel {

namespace {

// Every chunk of [0, n) in order on the caller: no workers, or a loop of one chunk.
void run_serial(std::size_t n, const Pool::Body& fn) {
  for (std::size_t c = 0; c < Pool::chunks(n); ++c) fn(Pool::bound(n, c), Pool::bound(n, c + 1));
}

}  // namespace

std::size_t Pool::chunks(std::size_t n) noexcept {
  return std::min(n, kChunks);
}

std::size_t Pool::bound(std::size_t n, std::size_t c) noexcept {
  const std::size_t k = chunks(n);
  return k == 0 ? 0 : n / k * c + std::min(c, n % k);
}

Pool::Pool(int threads) {
  // A loop has at most kChunks chunks: more threads than that would only wait.
  const int n = std::min(threads, static_cast<int>(kChunks));
  for (int i = 1; i < n; ++i) workers_.emplace_back([this] { work(); });
}

Pool::~Pool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  start_.notify_all();
  for (auto& t : workers_) t.join();
}

void Pool::run_chunks(std::unique_lock<std::mutex>& lock) {
  while (body_ != nullptr && next_ < total_) {
    const std::size_t c = next_++;
    const Body& fn = *body_;
    const std::size_t n = n_;
    lock.unlock();
    std::exception_ptr e;
    try {
      fn(bound(n, c), bound(n, c + 1));
    } catch (...) {
      e = std::current_exception();
    }
    lock.lock();
    if (e && !error_) error_ = e;
    if (++finished_ == total_) done_.notify_all();
  }
}

void Pool::work() {
  std::uint64_t seen = 0;
  std::unique_lock lock(mutex_);
  for (;;) {
    start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
    if (stopping_) return;
    seen = generation_;
    run_chunks(lock);
  }
}

void Pool::for_each(std::size_t n, const Body& fn) {
  if (workers_.empty() || chunks(n) < 2) return run_serial(n, fn);
  std::unique_lock lock(mutex_);
  body_ = &fn;
  n_ = n;
  next_ = 0;
  total_ = chunks(n);
  finished_ = 0;
  error_ = nullptr;
  ++generation_;
  start_.notify_all();
  run_chunks(lock);
  done_.wait(lock, [&] { return finished_ == total_; });
  body_ = nullptr;
  if (auto e = std::exchange(error_, nullptr)) std::rethrow_exception(e);
}

void for_each(Pool* pool, std::size_t n, const Pool::Body& fn) {
  if (pool != nullptr) return pool->for_each(n, fn);
  run_serial(n, fn);
}

}  // namespace swarmloc::parallel
