// parallel::Pool: every index exactly once, chunks fixed by the loop's length alone (so the
// same result for any thread count), errors back on the caller, and many loops in a row.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "swarmloc/parallel/pool.hpp"

using swarmloc::parallel::Pool;

TEST_CASE("pool: chunks cover 0 to n in order, contiguous, at most kChunks, sizes within one") {
  for (const std::size_t n : {0, 1, 2, 15, 16, 17, 1080, 4000}) {
    INFO("n " << n);
    const std::size_t k = Pool::chunks(n);
    CHECK(k == std::min<std::size_t>(n, Pool::kChunks));
    CHECK(Pool::bound(n, 0) == 0);
    CHECK(Pool::bound(n, k) == n);
    std::size_t lo = n, hi = 0;
    for (std::size_t c = 0; c < k; ++c) {
      const std::size_t size = Pool::bound(n, c + 1) - Pool::bound(n, c);
      lo = std::min(lo, size);
      hi = std::max(hi, size);
    }
    if (k > 0) CHECK(hi - lo <= 1);
  }
}

TEST_CASE("pool: every index is visited exactly once, by the workers too, for 1 to 4 threads") {
  for (int threads = 1; threads <= 4; ++threads) {
    Pool pool(threads);
    CHECK(pool.threads() == threads);
    for (const std::size_t n : {0, 1, 3, 16, 1000, 4000}) {
      INFO(threads << " threads, n " << n);
      std::vector<std::atomic<int>> hits(n);
      std::vector<std::pair<std::size_t, std::size_t>> seen;
      std::mutex m;
      pool.for_each(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) ++hits[i];
        std::lock_guard lock(m);
        seen.emplace_back(b, e);
      });
      int wrong = 0;
      for (auto& h : hits) wrong += h.load() != 1;
      CHECK(wrong == 0);
      // The chunks are the fixed ones, whichever thread ran them.
      std::sort(seen.begin(), seen.end());
      REQUIRE(seen.size() == Pool::chunks(n));
      for (std::size_t c = 0; c < seen.size(); ++c) {
        CHECK(seen[c].first == Pool::bound(n, c));
        CHECK(seen[c].second == Pool::bound(n, c + 1));
      }
    }
  }
}

TEST_CASE("pool: more threads than a loop has chunks are not started") {
  Pool pool(4096);
  CHECK(pool.threads() == static_cast<int>(Pool::kChunks));
  std::atomic<std::size_t> sum{0};
  pool.for_each(1000, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) sum += i;
  });
  CHECK(sum.load() == 999 * 1000 / 2);
}

TEST_CASE("pool: the workers do take chunks (two threads run at once)") {
  Pool pool(2);
  std::set<std::thread::id> ids;
  std::mutex m;
  std::atomic<int> inside{0}, most{0};
  for (int round = 0; round < 50 && ids.size() < 2; ++round)
    pool.for_each(Pool::kChunks, [&](std::size_t, std::size_t) {
      const int now = ++inside;
      int prev = most.load();
      while (now > prev && !most.compare_exchange_weak(prev, now)) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      --inside;
      std::lock_guard lock(m);
      ids.insert(std::this_thread::get_id());
    });
  CHECK(ids.size() == 2);
  CHECK(most.load() == 2);
}

TEST_CASE("pool: a loop with disjoint writes gives the same result for 1, 2 and 3 threads") {
  const auto run = [](Pool* pool) {
    std::vector<double> out(5000);
    swarmloc::parallel::for_each(pool, out.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) out[i] = std::sqrt(static_cast<double>(i)) * 1.5;
    });
    return out;
  };
  const auto serial = run(nullptr);
  Pool one(1), two(2), three(3);
  CHECK(run(&one) == serial);
  CHECK(run(&two) == serial);
  CHECK(run(&three) == serial);
}

TEST_CASE("pool: an exception in a chunk reaches the caller after the loop, and the pool goes on") {
  Pool pool(2);
  std::atomic<int> ran{0};
  CHECK_THROWS_AS(pool.for_each(100,
                                [&](std::size_t b, std::size_t) {
                                  ++ran;
                                  if (b == 0) throw std::runtime_error("chunk 0");
                                }),
                  std::runtime_error);
  CHECK(ran.load() == static_cast<int>(Pool::chunks(100)));  // the other chunks still ran
  std::atomic<std::size_t> sum{0};
  pool.for_each(100, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) sum += i;
  });
  CHECK(sum.load() == 4950);
}

TEST_CASE("pool: ten thousand short loops in a row, each complete when for_each returns") {
  Pool pool(2);
  std::vector<int> v(64, 0);
  for (int round = 1; round <= 10000; ++round) {
    pool.for_each(v.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) ++v[i];
    });
    if (v.front() != round || v.back() != round) FAIL("round " << round << " incomplete");
  }
  CHECK(std::accumulate(v.begin(), v.end(), 0) == 64 * 10000);
}
