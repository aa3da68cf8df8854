// The IO layer's two ways of summing the gap junctions (docs/model.md#inferior-olive-io): by
// index distance (the network's 5x5 squares have two distances) and gathered per cell (any
// junction graph). Each checks the other on the network's own junctions and a driven network.
#include "engine/neuron_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/network.h"
#include "engine/rng.h"

namespace vorbench {
namespace {

TEST(IoLayer, DistancePathFollowsGatherPathOnTheNetworkJunctions) {
  const int cells = 200, spare = 20, n = cells + spare;
  const std::vector<GapJunction> network = io_gap_junctions(cells, 3.0);
  // The same junctions plus weight-0 ones among spare cells at three more index distances:
  // five distances send the layer down the gathered path; the spare cells stay at rest and
  // the network's cells keep their neighbours.
  std::vector<GapJunction> gathered = network;
  for (int o = 2; o <= 4; ++o) gathered.push_back({cells, cells + o, 0.0});
  IoLayer by_distance(IoParams{}, n, 0.25, network), by_cell(IoParams{}, n, 0.25, gathered);
  Rng rng(29);
  std::vector<int> spikes_a, spikes_b;
  std::vector<double> times_a, times_b;
  int spike_count = 0;
  double max_dv = 0.0, max_dt = 0.0;
  for (int step = 0; step < 8000; ++step) {  // 2 s: ~4 Hz per cell, as in the network
    for (int q = 0; q < 2; ++q) {
      const int c = static_cast<int>(rng.next_u64() % cells);
      const double g = 2.2 * rng.uniform();
      (*by_distance.conductances(SynapseKind::kAmpa))[c] += g;
      (*by_cell.conductances(SynapseKind::kAmpa))[c] += g;
    }
    for (int q = 0; q < 2; ++q) {
      const int c = static_cast<int>(rng.next_u64() % cells);
      const double g = 0.5 * rng.uniform();
      (*by_distance.conductances(SynapseKind::kGaba))[c] += g;
      (*by_cell.conductances(SynapseKind::kGaba))[c] += g;
    }
    spikes_a.clear();
    spikes_b.clear();
    times_a.clear();
    times_b.clear();
    by_distance.step(step * 0.25, &spikes_a, &times_a);
    by_cell.step(step * 0.25, &spikes_b, &times_b);
    ASSERT_EQ(spikes_a, spikes_b) << "step " << step;
    for (std::size_t q = 0; q < times_a.size(); ++q)
      max_dt = std::max(max_dt, std::fabs(times_a[q] - times_b[q]));
    spike_count += static_cast<int>(spikes_a.size());
    for (int c = 0; c < n; ++c)
      max_dv = std::max(max_dv, std::fabs(by_distance.v_mV[c] - by_cell.v_mV[c]));
  }
  std::printf("spikes %d, largest difference %.3g mV, %.3g ms\n", spike_count, max_dv, max_dt);
  EXPECT_GT(spike_count, 2 * cells * 3);  // the cells fire (more than 3 Hz)
  // Both sum each cell's junctions in the same order in double precision: the same bits.
  EXPECT_EQ(max_dv, 0.0);
  EXPECT_EQ(max_dt, 0.0);
}

}  // namespace
}  // namespace vorbench
