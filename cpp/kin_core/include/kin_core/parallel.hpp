// Splits [0, n) into contiguous chunks over worker threads. Each worker gets its own index so
// that it can own its own (not thread-safe) KDL solver. Exceptions are rethrown in the caller.
#pragma once

#include <algorithm>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace kin_core {

/// Number of worker threads to use for n items when the caller asks for `requested`
/// (0 means all hardware threads).
inline int worker_count(long n, int requested) {
  int hw = static_cast<int>(std::thread::hardware_concurrency());
  int t = requested > 0 ? requested : std::max(hw, 1);
  return static_cast<int>(std::max(1L, std::min<long>(t, n)));
}

/// Calls body(worker, begin, end) on `workers` threads over contiguous chunks of [0, n).
inline void parallel_chunks(long n, int workers,
                            const std::function<void(int, long, long)>& body) {
  if (workers <= 1 || n <= 1) {
    body(0, 0, n);
    return;
  }
  std::vector<std::thread> threads;
  std::vector<std::exception_ptr> errors(workers);
  const long chunk = (n + workers - 1) / workers;
  for (int w = 0; w < workers; ++w) {
    const long begin = w * chunk;
    const long end = std::min(n, begin + chunk);
    threads.emplace_back([&, w, begin, end] {
      try {
        if (begin < end) body(w, begin, end);
      } catch (...) {
        errors[w] = std::current_exception();
      }
    });
  }
  for (auto& t : threads) t.join();
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace kin_core
