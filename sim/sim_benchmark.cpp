#include "sim/sim_benchmark.h"

#include <time.h>

#include <chrono>
#include <cstdio>

#include "sim/sim_backend.h"

namespace vorbench::sim {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// CPU time of the whole process (llvmpipe renders on worker threads): on a shared machine the
// wall-clock rate drops with the load, the CPU-time rate much less.
double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

void print_sim_benchmark(std::ostream& out, const std::string& model_path) {
  SimBackendOptions options;
  options.model_path = model_path;
  char line[200];
  {
    SimBackend backend(options);
    // The h150 scenario's motion with the eyes counter-rotating, 1 ms control steps.
    backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0));
    const int control_steps = 100000;
    const auto t0 = Clock::now();
    const double cpu0 = process_cpu_s();
    HeadState s;
    for (int i = 0; i < control_steps; ++i) {
      s = backend.step(EyeVelocityCommand{-s.head_velocity_deg_s(Plane::kHorizontal), 0.0},
                       options.physics_dt_s);
    }
    const double elapsed = seconds_since(t0);
    const double cpu = process_cpu_s() - cpu0;
    std::snprintf(line, sizeof line,
                  "sim physics: %d steps of %.1f ms in %.2f s: %.0f steps/s (%.0fx real time); "
                  "%.0f steps per CPU second\n",
                  control_steps, options.physics_dt_s * 1e3, elapsed, control_steps / elapsed,
                  control_steps * options.physics_dt_s / elapsed, control_steps / cpu);
    out << line;
  }
  for (const auto& size : {std::pair{320, 240}, std::pair{640, 480}}) {
    options.eye_width_px = size.first;
    options.eye_height_px = size.second;
    SimBackend backend(options);
    backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0));
    CameraFrame frame;
    const auto t_context = Clock::now();
    backend.capture(Camera::kLeftEye, &frame);  // makes the GL context
    const double context_s = seconds_since(t_context);
    const int frames = size.first <= 320 ? 400 : 150;
    const auto t0 = Clock::now();
    const double cpu0 = process_cpu_s();
    for (int i = 0; i < frames; ++i) {
      backend.step({}, backend.frame_period_s());
      backend.capture(Camera::kLeftEye, &frame);
    }
    const double elapsed = seconds_since(t0);
    const double cpu = process_cpu_s() - cpu0;
    std::snprintf(line, sizeof line,
                  "sim render %dx%d (eye camera, incl. readback and %d physics steps/frame): "
                  "%.0f frames/s, %.2f CPU ms/frame (context %.2f s)\n",
                  size.first, size.second, backend.steps_per_frame(), frames / elapsed,
                  1e3 * cpu / frames, context_s);
    out << line;
  }
}

}  // namespace vorbench::sim
