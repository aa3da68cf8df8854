#include "engine/thread_pool.h"

#include <stdexcept>

namespace vorbench {

namespace {
// A worker spins this many times (0.1-1 ms, by the CPU's pause) before it sleeps: a network step at x1 is a few
// microseconds, so the next job comes while it still spins, and a futex wake-up (several
// microseconds on a virtual machine) is saved; a longer pause sleeps, so that an idle pool takes
// no core from others.
constexpr int kSpins = 20000;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

constexpr int kMaxTasks = 0xffff;  // the count's 16 bits in the job word
constexpr int kMaskTasks = 16;     // up to this many tasks the low 16 bits are a claimed mask
}  // namespace

ThreadPool::ThreadPool(int threads) {
  if (threads < 1) throw std::invalid_argument("ThreadPool: threads must be at least 1");
  workers_.reserve(threads - 1);
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true);
  wake_.fetch_add(1);
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::take_tasks(std::uint32_t generation, int self) {
  const int threads = size();
  std::uint64_t word = job_.load(std::memory_order_acquire);
  for (;;) {
    if (static_cast<std::uint32_t>(word >> 32) != generation) return;
    const int count = static_cast<int>(word >> 16 & 0xffff);
    const std::uint32_t low = static_cast<std::uint32_t>(word & 0xffff);
    int k = -1;
    std::uint64_t claimed = word;
    if (count <= kMaskTasks) {
      // This thread's own tasks first (self, self + threads, ...), then the last unclaimed one
      // of another thread (which that thread would reach last).
      for (int j = self; j < count && k < 0; j += threads)
        if (!(low >> j & 1u)) k = j;
      for (int j = count - 1; j >= 0 && k < 0; --j)
        if (!(low >> j & 1u)) k = j;
      if (k < 0) return;
      claimed = word | std::uint64_t{1} << k;
    } else {
      if (static_cast<int>(low) >= count) return;
      k = static_cast<int>(low);
      claimed = word + 1;
    }
    if (!job_.compare_exchange_weak(word, claimed, std::memory_order_acq_rel,
                                    std::memory_order_acquire))
      continue;  // word holds the current value: try again
    try {
      fn_(ctx_, k);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    done_.fetch_add(1, std::memory_order_acq_rel);
    word = job_.load(std::memory_order_acquire);
  }
}

void ThreadPool::worker_loop(int self) {
  std::uint32_t seen = 0;
  for (;;) {
    // Wait for a new generation: spin, then sleep on the futex. sleepers_ tells the caller
    // whether a wake-up is needed (both sides sequentially consistent: either the caller sees
    // the sleeper or the sleeper sees the new generation).
    std::uint32_t g = wake_.load(std::memory_order_acquire);
    for (int s = 0; g == seen && s < kSpins; ++s) {
      cpu_relax();
      g = wake_.load(std::memory_order_acquire);
    }
    while (g == seen) {
      sleepers_.fetch_add(1);
      wake_.wait(seen);
      sleepers_.fetch_sub(1);
      g = wake_.load(std::memory_order_acquire);
    }
    seen = g;
    if (stop_.load()) return;
    take_tasks(g, self);
  }
}

void ThreadPool::run_erased(int count, Fn fn, void* ctx) {
  if (count <= 0) return;
  if (workers_.empty() || count == 1) {
    for (int k = 0; k < count; ++k) fn(ctx, k);
    return;
  }
  if (count > kMaxTasks) throw std::invalid_argument("ThreadPool: at most 65535 tasks per run");
  fn_ = fn;
  ctx_ = ctx;
  done_.store(0, std::memory_order_relaxed);
  const std::uint32_t generation = wake_.load(std::memory_order_relaxed) + 1;
  job_.store(pack(generation, count, 0));  // sequentially consistent: publishes fn_, ctx_
  wake_.store(generation);
  if (sleepers_.load() > 0) wake_.notify_all();
  take_tasks(generation, 0);
  // The tasks the workers claimed: every one of them ends before the next job is written.
  for (int s = 0; done_.load(std::memory_order_acquire) != count; ++s) {
    if (s < kSpins)
      cpu_relax();
    else
      std::this_thread::yield();
  }
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

}  // namespace vorbench
