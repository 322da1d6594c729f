// The one place that spreads work over threads. Work items are independent and each writes only
// its own outputs, so results do not depend on the thread count.
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace semtwin {

// Calls body(begin, end) on contiguous chunks of [0, count), on `threads` threads (1: inline,
// 0: one per hardware core). Chunks are interleaved so uneven items share out evenly.
template <typename Body>
void parallel_for(int count, int threads, Body body) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, count);
  if (threads <= 1) {
    if (count > 0) body(0, count);
    return;
  }
  const int chunks = std::min(count, threads * 8);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([=, &body] {
      for (int c = t; c < chunks; c += threads) {
        body(static_cast<int>(static_cast<long long>(count) * c / chunks),
             static_cast<int>(static_cast<long long>(count) * (c + 1) / chunks));
      }
    });
  }
  for (auto& thread : pool) thread.join();
}

}  // namespace semtwin
