// A persistent pool of threads for the network's per-step work (network.threads): the workers
// start once with the network and wait between steps, so that a 0.25 ms step costs no thread
// creation, only a wake-up. run(count, task) runs task(0) .. task(count - 1), each exactly once,
// over the caller and the workers, and returns when all have finished. Thread j (the caller 0,
// the workers 1 ..) takes its own tasks j, j + threads, ... first and then any other that is
// still unclaimed, so a thread without a core delays only the task it has claimed. The tasks
// must not depend on which thread runs them: each writes its own part of the data, and the
// results are those of running them one by one. The preference is for the caches: a caller
// that gives part j of its data to task j in every call gets each part on one core (at x8 on
// two threads, 1.2x less wall time than the first free thread taking the next task).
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
  void worker_loop(int self);
  // Claims and runs tasks of generation `generation` until none is left (or a newer job is up);
  // `self` is the thread's index (the caller 0, the workers 1 ..).
  void take_tasks(std::uint32_t generation, int self);

  // A task is claimed by a compare-and-swap on job_: generation (high 32 bits), the task count
  // (bits 16-31) and, up to 16 tasks, a bit per claimed task (low 16 bits; beyond 16 tasks, the
  // next task in order) in one word, so that a worker that wakes late cannot claim a task of a
  // finished job. The caller waits only for claimed tasks: when the workers are slow to wake (a
  // loaded machine), it runs the tasks itself.
  static std::uint64_t pack(std::uint32_t generation, int count, std::uint32_t low) {
    return static_cast<std::uint64_t>(generation) << 32 | static_cast<std::uint64_t>(count) << 16 |
           low;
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
