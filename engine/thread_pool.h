// A persistent pool of threads for the network's per-step work (network.threads): the workers
// start once with the network and wait between steps, so that a 0.25 ms step costs no thread
// creation, only a wake-up. run(count, task) runs task(0) .. task(count - 1), each exactly once,
// over the caller and the workers, and returns when all have finished. Which thread runs which
// task is not fixed (the first free one takes the next), so the tasks must not depend on it:
// each writes its own part of the data, and the results are those of running them one by one.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace vorbench {

class ThreadPool {
 public:
  // `threads` in all, the caller included (threads - 1 workers are started).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs task(k) for k in [0, count) and waits for all of them; an exception of a task is
  // rethrown here (the first one, after every task has ended).
  template <class Task>
  void run(int count, Task&& task) {
    using T = std::remove_reference_t<Task>;
    run_erased(
        count, [](void* ctx, int k) { (*static_cast<T*>(ctx))(k); },
        const_cast<void*>(static_cast<const void*>(&task)));
  }

  // The half-open range [begin, end) of part `part` of `parts` equal parts of [0, n).
  static void split(int n, int parts, int part, int* begin, int* end) {
    *begin = static_cast<int>(static_cast<long long>(n) * part / parts);
    *end = static_cast<int>(static_cast<long long>(n) * (part + 1) / parts);
  }

 private:
  using Fn = void (*)(void*, int);
  void run_erased(int count, Fn fn, void* ctx);
  void worker_loop();
  // Claims and runs tasks of generation `generation` until none is left (or a newer job is up).
  void take_tasks(std::uint32_t generation);

  // A task is claimed by a compare-and-swap on job_: generation (high 32 bits), the next task
  // (bits 16-31) and the task count (low 16 bits) in one word, so that a worker that wakes late
  // cannot claim a task of a finished job. The caller waits only for claimed tasks: when the
  // workers are slow to wake (a loaded machine), it runs the tasks itself.
  static std::uint64_t pack(std::uint32_t generation, int next, int count) {
    return static_cast<std::uint64_t>(generation) << 32 | static_cast<std::uint64_t>(next) << 16 |
           static_cast<std::uint64_t>(count);
  }
  std::vector<std::thread> workers_;
  // The job's function (written before job_ publishes its generation; read only by a thread that
  // claimed one of its tasks, which the caller waits for before it writes the next).
  Fn fn_ = nullptr;
  void* ctx_ = nullptr;
  std::atomic<std::uint64_t> job_{0};
  std::atomic<int> done_{0};            // tasks of the current job finished
  std::atomic<std::uint32_t> wake_{0};  // the generation, for the sleeping workers' futex
  std::atomic<int> sleepers_{0};        // workers blocked in wake_.wait
  std::atomic<bool> stop_{false};
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

}  // namespace vorbench
