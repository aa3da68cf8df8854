// Google Benchmark of the simulated head (not a test; run build/tests/sim/sim_gbench):
// one 1 ms physics step under the h150 motion, and one eye frame at 320x240 and 640x480.
#include <benchmark/benchmark.h>

#include "sim/sim_backend.h"

namespace {

void BM_PhysicsStep(benchmark::State& state) {
  vorbench::sim::SimBackend backend{vorbench::sim::SimBackendOptions{}};
  vorbench::HeadState s =
      backend.start(vorbench::HeadMotion::sinusoid(vorbench::Plane::kHorizontal, 150.0, 1.0));
  for (auto _ : state) {
    s = backend.step({-s.head_velocity_deg_s(vorbench::Plane::kHorizontal), 0.0}, 0.001);
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PhysicsStep);

void BM_RenderEye(benchmark::State& state) {
  vorbench::sim::SimBackendOptions options;
  options.eye_width_px = static_cast<int>(state.range(0));
  options.eye_height_px = static_cast<int>(state.range(0) * 3 / 4);
  vorbench::sim::SimBackend backend{options};
  backend.start(vorbench::HeadMotion::sinusoid(vorbench::Plane::kHorizontal, 150.0, 1.0));
  vorbench::CameraFrame frame;
  backend.capture(vorbench::Camera::kLeftEye, &frame);  // GL context outside the timing
  for (auto _ : state) {
    backend.step({}, 0.001);
    backend.capture(vorbench::Camera::kLeftEye, &frame);
    benchmark::DoNotOptimize(frame.rgb.data());
  }
  state.SetItemsProcessed(state.iterations());
}
// Real time: llvmpipe renders on worker threads the CPU timer of this thread does not see.
BENCHMARK(BM_RenderEye)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
