// Google Benchmark of the engine's hot kernels (not a test; run build/tests/engine/engine_gbench).
// Each neuron layer has the network's size (200 cells) and is driven, step after step, by
// synthetic input whose rates resemble the network's under `vorbench bench` (PC ~100 Hz, IO a
// few Hz, VN ~40 Hz; the counters report the rates reached), so that the share of cells on the
// slow paths (inside a spike, near threshold) is realistic. One iteration is one 0.25 ms step
// of the layer. BM_Network is the whole network of `vorbench bench` per 2 ms loop step.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "engine/fast_math.h"
#include "engine/gate_table.h"
#include "engine/network.h"
#include "engine/neuron_io.h"
#include "engine/neuron_pc_reduced.h"
#include "engine/neuron_vn.h"
#include "engine/rng.h"

namespace vorbench {
namespace {

constexpr int kCells = 200;
constexpr double kDtMs = 0.25;
constexpr int kPatternSteps = 64;

// kPatternSteps x kCells increments: w_nS with probability p per cell and step, else 0.
std::vector<double> input_pattern(std::uint64_t seed, double p, double w_nS) {
  Rng rng(seed);
  std::vector<double> pattern(kPatternSteps * kCells);
  for (double& x : pattern) x = rng.uniform() < p ? w_nS * (0.5 + rng.uniform()) : 0.0;
  return pattern;
}

void add_row(std::vector<double>* g, const std::vector<double>& pattern, long long step) {
  const double* row = pattern.data() + (step % kPatternSteps) * kCells;
  for (int i = 0; i < kCells; ++i) (*g)[i] += row[i];
}

template <class Layer, class Drive>
void run_layer_benchmark(benchmark::State& state, Layer& layer, Drive&& drive) {
  std::vector<int> idx;
  std::vector<double> times;
  long long step = 0, spikes = 0;
  for (; step < 4000; ++step) {  // 1 s to reach the driven regime
    drive(step);
    idx.clear();
    times.clear();
    layer.step(step * kDtMs, &idx, &times);
  }
  const long long first = step;
  for (auto _ : state) {
    drive(step);
    idx.clear();
    times.clear();
    layer.step(step * kDtMs, &idx, &times);
    spikes += static_cast<long long>(idx.size());
    ++step;
  }
  const double seconds = (step - first) * kDtMs * 1e-3;
  state.counters["rate_Hz"] = spikes / seconds / kCells;
  state.counters["per_cell"] =  // seconds per cell and step
      benchmark::Counter(static_cast<double>(state.iterations()) * kCells,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetItemsProcessed(state.iterations() * kCells);
}

// Excitatory (AMPA) and inhibitory (GABA) drive: (probability per cell and step, weight nS).
struct Drive {
  double ampa_p, ampa_nS, gaba_p, gaba_nS;
};

template <class Layer>
void run_driven(benchmark::State& state, Layer& layer, Drive d, std::uint64_t seed) {
  const auto ampa = input_pattern(seed, d.ampa_p, d.ampa_nS);
  const auto gaba = input_pattern(seed + 1, d.gaba_p, d.gaba_nS);
  const auto nmda = input_pattern(seed + 2, 0.001, 7.0);  // VN only: climbing-fibre NMDA
  run_layer_benchmark(state, layer, [&](long long k) {
    add_row(&layer.g_ampa_nS, ampa, k);
    add_row(&layer.g_gaba_nS, gaba, k);
    if constexpr (requires { layer.g_nmda_nS; }) add_row(&layer.g_nmda_nS, nmda, k);
  });
}

void BM_PcReducedStep(benchmark::State& state) {
  PcReducedLayer layer(PcReducedParams{}, kCells, kDtMs);
  run_driven(state, layer, {0.5, 0.75, 0.05, 1.0}, 1);
}
BENCHMARK(BM_PcReducedStep);

void BM_IoStep(benchmark::State& state) {
  IoLayer layer(IoParams{}, kCells, kDtMs, io_gap_junctions(kCells, 3.0));
  run_driven(state, layer, {0.013, 1.2, 0.005, 0.4}, 3);
}
BENCHMARK(BM_IoStep);

void BM_VnStep(benchmark::State& state) {
  VnLayer layer(VnParams{}, kCells, kDtMs);
  run_driven(state, layer, {0.5, 0.31, 0.02, 1.5}, 5);
}
BENCHMARK(BM_VnStep);

void BM_Network(benchmark::State& state) {
  NetworkParams params;
  Network net(params, 1);
  const double loop_ms = 2.0, peak_deg_s = 150.0;
  long long k = 0;
  for (auto _ : state) {
    const double h = peak_deg_s * std::sin(2.0 * std::numbers::pi * k * loop_ms * 1e-3);
    net.set_inputs(h, std::max(0.0, h) / peak_deg_s, std::max(0.0, -h) / peak_deg_s);
    benchmark::DoNotOptimize(net.advance_to(++k * loop_ms));
  }
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * loop_ms * 1e-3, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Network)->Unit(benchmark::kMicrosecond);

void BM_ExpFast(benchmark::State& state) {
  std::vector<double> x(kCells), y(kCells);
  for (int i = 0; i < kCells; ++i) x[i] = -0.001 * i;
  for (auto _ : state) {
    for (int i = 0; i < kCells; ++i) y[i] = exp_fast(x[i]);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kCells);
}
BENCHMARK(BM_ExpFast);

void BM_GateTableRelax(benchmark::State& state) {
  const GateTable table(pc_ca_rates, 0.125);
  const GateTableView view = table.view();
  std::vector<double> v(kCells), x(kCells, 0.1);
  for (int i = 0; i < kCells; ++i) v[i] = -70.0 + 0.2 * i;
  for (auto _ : state) {
    for (int i = 0; i < kCells; ++i) x[i] = view.relax_fixed_step(x[i], v[i]);
    benchmark::DoNotOptimize(x.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kCells);
}
BENCHMARK(BM_GateTableRelax);

}  // namespace
}  // namespace vorbench

BENCHMARK_MAIN();
