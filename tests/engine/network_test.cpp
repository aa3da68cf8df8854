// The network against Table I, its weight ranges, reproducibility and parameter checks.
#include "engine/network.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

namespace vorbench {
namespace {

TEST(Network, TopologyEqualsTableOne) {
  NetworkParams p;
  Network net(p, 1);
  EXPECT_EQ(net.pfpc().weights().size(), 400000u);  // 2000 GC x 200 PC
  EXPECT_EQ(net.mfvn().weights().size(), 20000u);   // 100 MF x 200 VN
  EXPECT_EQ(net.pc().size(), 200);                  // PC->VN, IO->PC, IO->VN: one each
  EXPECT_EQ(net.io().size(), 200);
  EXPECT_EQ(net.vn().size(), 200);
  const auto& gj = net.io().junctions;
  EXPECT_EQ(gj.size(), 320u);
  std::map<int, int> degree;
  std::set<std::pair<int, int>> pairs;
  for (const auto& j : gj) {
    EXPECT_DOUBLE_EQ(j.w_nS, 3.0);
    EXPECT_EQ(j.a / 100, j.b / 100) << "junctions stay inside the agonist or antagonist group";
    EXPECT_EQ(j.a / 25, j.b / 25) << "junctions stay inside a 5x5 square";
    EXPECT_TRUE(pairs.insert({std::min(j.a, j.b), std::max(j.a, j.b)}).second);
    ++degree[j.a];
    ++degree[j.b];
  }
  for (const auto& [cell, d] : degree) EXPECT_LE(d, 4);
  for (double w : net.pfpc().weights()) ASSERT_DOUBLE_EQ(w, 4.0);
  for (double w : net.mfvn().weights()) ASSERT_DOUBLE_EQ(w, 0.0);
}

// A few simulated seconds of strong, varying input with both rules on.
Network run_network(std::uint64_t seed, double seconds, std::vector<SpikeEvent>* raster) {
  NetworkParams p;
  Network net(p, seed);
  net.set_recording(raster != nullptr);
  for (int k = 0; k < static_cast<int>(seconds * 500); ++k) {
    const double h = 150.0 * std::sin(2 * M_PI * k * 0.002);
    net.set_inputs(h, std::max(0.0, h / 150.0), std::max(0.0, -h / 150.0));
    net.advance_to((k + 1) * 2.0);
  }
  if (raster) *raster = net.raster();
  return net;
}

TEST(Network, WeightsStayInTheirRanges) {
  Network net = run_network(3, 4.0, nullptr);
  for (double w : net.pfpc().weights()) {
    ASSERT_GE(w, 0.0);
    ASSERT_LE(w, 10.0);
  }
  bool changed = false;
  for (double w : net.mfvn().weights()) {
    ASSERT_GE(w, 0.0);
    ASSERT_LE(w, 1.0);
    changed |= w != 0.0;
  }
  EXPECT_TRUE(changed) << "MF-VN plasticity did nothing";
}

TEST(Network, SameSeedSameBitsOtherSeedOtherOutput) {
  std::vector<SpikeEvent> a, b, c;
  Network na = run_network(42, 1.0, &a);
  Network nb = run_network(42, 1.0, &b);
  Network nc = run_network(43, 1.0, &c);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].t_ms, b[k].t_ms);
    ASSERT_EQ(a[k].neuron, b[k].neuron);
    ASSERT_EQ(a[k].population, b[k].population);
  }
  EXPECT_EQ(na.pfpc().weights(), nb.pfpc().weights());
  EXPECT_EQ(na.mfvn().weights(), nb.mfvn().weights());
  bool differs = a.size() != c.size();
  for (size_t k = 0; !differs && k < a.size(); ++k)
    differs = a[k].t_ms != c[k].t_ms || a[k].neuron != c[k].neuron;
  EXPECT_TRUE(differs);
  EXPECT_NE(na.pfpc().weights(), nc.pfpc().weights());
}

template <typename Mutate>
std::string construction_error(Mutate mutate) {
  NetworkParams p;
  mutate(p);
  try {
    Network net(p, 1);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Network, InvalidParametersAreRefusedNamingTheParameter) {
  EXPECT_NE(construction_error([](NetworkParams& p) { p.vn.c_pF = -2; }).find("vn.c_pF"),
            std::string::npos);
  EXPECT_NE(construction_error([](NetworkParams& p) {
              p.pc.g_leak_mS_cm2 = NAN;
            }).find("pc.g_leak_mS_cm2"),
            std::string::npos);
  EXPECT_NE(construction_error([](NetworkParams& p) { p.io.c_pF = 0; }).find("io.c_pF"),
            std::string::npos);
  EXPECT_NE(construction_error([](NetworkParams& p) {
              p.pfpc_w_initial_nS = 12;
            }).find("network.pfpc_w_initial_nS"),
            std::string::npos);
  EXPECT_NE(construction_error([](NetworkParams& p) {
              p.mfvn_w_initial_nS = -0.1;
            }).find("network.mfvn_w_initial_nS"),
            std::string::npos);
  EXPECT_NE(construction_error([](NetworkParams& p) {
              p.pfpc.beta_nS = -1;
            }).find("plasticity.pfpc_beta_nS"),
            std::string::npos);
  EXPECT_NE(construction_error([](NetworkParams& p) { p.dt_ms = 0.3; }).find("network.dt_ms"),
            std::string::npos);
}

TEST(Network, SwitchesReallyTurnComponentsOff) {
  NetworkParams p;
  Network net(p, 5);
  net.switches.learning = false;
  for (int k = 0; k < 500; ++k) {
    net.set_inputs(100.0, 1.0, 0.0);
    net.advance_to((k + 1) * 2.0);
  }
  for (double w : net.pfpc().weights()) ASSERT_DOUBLE_EQ(w, 4.0);
  for (double w : net.mfvn().weights()) ASSERT_DOUBLE_EQ(w, 0.0);
  net.switches.propagation = false;
  net.switches.generation = false;
  const SpikeCounts c = net.advance_to(1200.0);
  EXPECT_EQ(c.gc, 0);
  EXPECT_EQ(c.mf, 0);
}

}  // namespace
}  // namespace vorbench

namespace vorbench {
namespace {

TEST(Network, TheFullPurkinjeModelIsSelectable) {
  // The full model in its tonic mode (bias current, Table II currents): its PCs fire at the
  // model's fast tonic rate, which the reduced model never reaches.
  NetworkParams p;
  p.pc_full_model = true;
  p.pc_full.i_bias_uA_cm2 = 55.0;
  Network full(p, 2);
  full.set_inputs(0.0, 0.0, 0.0);
  const SpikeCounts c = full.advance_to(200.0);
  EXPECT_GT((c.pc[0] + c.pc[1]) / 200.0 / 0.2, 300.0);  // Hz per cell
  p.pc_full_model = false;
  Network reduced(p, 2);
  reduced.set_inputs(0.0, 0.0, 0.0);
  const SpikeCounts r = reduced.advance_to(200.0);
  EXPECT_LT((r.pc[0] + r.pc[1]) / 200.0 / 0.2, 300.0);
}

}  // namespace
}  // namespace vorbench

#include "engine/neuron_models.h"

namespace vorbench {
namespace {

TEST(Network, PurkinjeModelsAreMadeByName) {
  EXPECT_EQ(pc_model_names(), (std::vector<std::string>{"pc_reduced", "pc_full"}));
  NetworkParams p;
  EXPECT_EQ(pc_model_name(p), "pc_reduced");
  p.pc_full_model = true;
  EXPECT_EQ(pc_model_name(p), "pc_full");
  for (const std::string& name : pc_model_names()) {
    const auto layer = make_pc_layer(name, p, 10, p.dt_ms);
    EXPECT_EQ(layer->size(), 10) << name;
    EXPECT_NE(layer->conductances(SynapseKind::kAmpa), nullptr) << name;
    EXPECT_EQ(layer->conductances(SynapseKind::kNmda), nullptr) << name;
    layer->set_substeps(3);
    EXPECT_EQ(layer->substep_count(), 3) << name;
    std::vector<int> spiking;
    std::vector<double> times;
    for (int k = 0; k < 400; ++k) {  // 100 ms of strong AMPA drive on the new sub-step grid
      for (double& g : *layer->conductances(SynapseKind::kAmpa)) g += 2.0;
      layer->step(k * p.dt_ms, &spiking, &times);
    }
    EXPECT_EQ(spiking.size(), times.size()) << name;
    for (double t : times) EXPECT_TRUE(t >= 0.0 && t <= 400 * p.dt_ms) << name;
  }
  // IO and VN take the same sub-step setting through the interface.
  IoLayer io(p.io, 4, p.dt_ms, {});
  VnLayer vn(p.vn, 4, p.dt_ms);
  for (NeuronLayer* layer : {static_cast<NeuronLayer*>(&io), static_cast<NeuronLayer*>(&vn)}) {
    layer->set_substeps(2);
    EXPECT_EQ(layer->substep_count(), 2);
    std::vector<int> spiking;
    std::vector<double> times;
    for (int k = 0; k < 400; ++k) {
      for (double& g : *layer->conductances(SynapseKind::kAmpa)) g += 2.0;
      layer->step(k * p.dt_ms, &spiking, &times);
    }
    EXPECT_FALSE(spiking.empty());
  }
  EXPECT_EQ(io.conductances(SynapseKind::kNmda), nullptr);
  EXPECT_EQ(vn.conductances(SynapseKind::kNmda), &vn.g_nmda_nS);
  try {
    make_pc_layer("pc_hh", p, 10, p.dt_ms);
    ADD_FAILURE() << "made an unknown model";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pc_reduced, pc_full"), std::string::npos) << e.what();
  }
  // The network runs the model the parameters pick, through the same interface.
  Network full(p, 1);
  EXPECT_EQ(full.pc().substep_count(), make_pc_layer("pc_full", p, 1, p.dt_ms)->substep_count());
}

// A granular state held for several steps drives the PCs on each but, marked not plastic after
// its first, is taught once (loop.sensed.teach_once_per_visit): LTP of one PF spike per cell.
TEST(Network, ANonPlasticGranularStateDrivesButDoesNotTeach) {
  auto ltp_after = [](bool plastic_repeats) {
    NetworkParams p;
    p.pfpc.alpha_nS = 0.0;         // LTP only: nothing else moves the weights
    p.pfpc.ltp_cf_window_s = 0.0;  // eq. (20)'s (the balanced LTP is nothing without LTD)
    Network n(p, 1);
    const double w0 = n.pfpc().weight(20, 0);
    for (int k = 0; k < 4; ++k) {
      n.set_gc_state(5, k == 0 || plastic_repeats);  // state 5: GCs 20-23
      n.advance_to((k + 1) * p.gc.state_ms);
    }
    return n.pfpc().weight(20, 0) - w0;
  };
  const double beta = NetworkParams{}.pfpc.beta_nS;
  EXPECT_NEAR(ltp_after(true), 4 * beta, 1e-12);
  EXPECT_NEAR(ltp_after(false), beta, 1e-12);
}

// network.scale: Table I's counts times the factor, computed here from the paper's numbers.
TEST(Network, ScaleTwoDoublesThePopulations) {
  NetworkParams p;
  p.scale = 2;
  Network net(p, 1);
  const int mf = 2 * 100, gc = 2 * 2000, cells = 2 * 200;  // cells: PC, IO, VN each
  EXPECT_EQ(net.params().mf.fibres, mf);
  EXPECT_EQ(net.params().gc.cells, gc);
  EXPECT_EQ(net.params().gc.active_per_state, 2 * 4);  // each state the same fraction of GCs
  EXPECT_EQ(net.pc().size(), cells);
  EXPECT_EQ(net.io().size(), cells);
  EXPECT_EQ(net.vn().size(), cells);
  // All-to-all PF-PC and MF-VN: each PC and VN has twice the inputs, and there are twice the
  // cells; the one-to-one pathways and the gap junctions (5x5 squares) double.
  EXPECT_EQ(net.pfpc().weights().size(), static_cast<std::size_t>(gc) * cells);  // 1.6 M
  EXPECT_EQ(net.mfvn().weights().size(), static_cast<std::size_t>(mf) * cells);  // 80,000
  EXPECT_EQ(net.io().junctions.size(), 2u * 320u);
  // scaled() is the network's own description: building from it does not scale again.
  Network again(net.params(), 1);
  EXPECT_EQ(again.pc().size(), cells);
}

// PC and VN rates per cell over a short run with both rules on.
std::pair<double, double> pc_vn_rates_hz(const NetworkParams& base, double seconds) {
  NetworkParams p = base;
  p.mfvn_w_initial_nS = 0.5;  // the VN fire from the start, through MF -> VN
  Network net(p, 5);
  long long pc = 0, vn = 0;
  const int steps = static_cast<int>(seconds * 500);
  for (int k = 0; k < steps; ++k) {
    const double h = 150.0 * std::sin(2 * M_PI * k * 0.002);
    net.set_inputs(h, std::max(0.0, h / 150.0), std::max(0.0, -h / 150.0));
    const SpikeCounts c = net.advance_to((k + 1) * 2.0);
    pc += c.pc[0] + c.pc[1];
    vn += c.vn[0] + c.vn[1];
  }
  const double cells = net.pc().size();
  return {pc / cells / seconds, vn / cells / seconds};
}

// The efficacies divided by the factor: the PCs and VN of a network twice the size fire as those
// of the paper's network, within 10% (different PCs' gains and inputs are drawn, so not
// exactly); without the division (efficacy left at scale 1's), the PCs fire far above the band.
TEST(Network, ScaleTwoKeepsThePcAndVnRates) {
  NetworkParams one;
  const auto [pc1, vn1] = pc_vn_rates_hz(one, 2.0);
  NetworkParams two;
  two.scale = 2;
  const auto [pc2, vn2] = pc_vn_rates_hz(two, 2.0);
  EXPECT_GT(pc1, 20.0);
  EXPECT_GT(vn1, 5.0);
  EXPECT_NEAR(pc2 / pc1, 1.0, 0.10) << "PC " << pc1 << " Hz at x1, " << pc2 << " Hz at x2";
  EXPECT_NEAR(vn2 / vn1, 1.0, 0.10) << "VN " << vn1 << " Hz at x1, " << vn2 << " Hz at x2";
  NetworkParams undivided = two;
  undivided.calibration.pfpc_conductance_scale *= 2;  // cancels the PF-PC division
  const double pc_undivided = pc_vn_rates_hz(undivided, 2.0).first;
  EXPECT_GT(pc_undivided / pc1, 1.3) << "the band would not see a missing division";
}

}  // namespace
}  // namespace vorbench

namespace vorbench {
namespace {

// network.threads: the same run on 1 and 2 threads at scale 2 (rows split across the threads,
// the layers side by side) gives the same spikes, at the same times, and the same weights, bit
// for bit. The run has PF, MF, CF and PC spikes in most steps, so every split path is taken: the
// deliveries with their LTP, both LTD rules, and the three layers.
TEST(Network, TwoThreadsGiveTheBitsOfOne) {
  struct Outcome {
    std::vector<SpikeEvent> raster;
    std::vector<double> pfpc, mfvn;
    long long pc = 0, io = 0, vn = 0;
  };
  auto run = [](int threads) {
    NetworkParams p;
    p.scale = 2;
    p.threads = threads;
    p.mfvn_w_initial_nS = 0.5;  // the VN fire from the start, so that PC spikes meet VN activity
    Network net(p, 7);
    net.set_recording(true);
    Outcome o;
    for (int k = 0; k < 500; ++k) {  // 1 s
      const double h = 150.0 * std::sin(2 * M_PI * k * 0.002);
      net.set_inputs(h, std::max(0.0, h / 150.0), std::max(0.0, -h / 150.0));
      const SpikeCounts c = net.advance_to((k + 1) * 2.0);
      o.pc += c.pc[0] + c.pc[1];
      o.io += c.io[0] + c.io[1];
      o.vn += c.vn[0] + c.vn[1];
    }
    o.raster = net.raster();
    o.pfpc = net.pfpc().weights();
    o.mfvn = net.mfvn().weights();
    return o;
  };
  const Outcome one = run(1), two = run(2);
  ASSERT_GT(one.io, 100) << "too few CF spikes to exercise the PF-PC LTD";
  ASSERT_GT(one.pc, 10000);
  ASSERT_GT(one.vn, 1000);
  EXPECT_EQ(two.pc, one.pc);
  EXPECT_EQ(two.io, one.io);
  EXPECT_EQ(two.vn, one.vn);
  ASSERT_EQ(two.raster.size(), one.raster.size());
  for (size_t k = 0; k < one.raster.size(); ++k) {
    ASSERT_EQ(two.raster[k].population, one.raster[k].population) << "spike " << k;
    ASSERT_EQ(two.raster[k].neuron, one.raster[k].neuron) << "spike " << k;
    ASSERT_EQ(two.raster[k].t_ms, one.raster[k].t_ms) << "spike " << k;
  }
  // The weights moved (both rules acted), and are equal to the last bit.
  const NetworkParams p;
  EXPECT_NE(one.pfpc, std::vector<double>(one.pfpc.size(), p.pfpc_w_initial_nS));
  EXPECT_NE(one.mfvn, std::vector<double>(one.mfvn.size(), 0.5));
  EXPECT_TRUE(two.pfpc == one.pfpc) << "PF-PC weights differ";
  EXPECT_TRUE(two.mfvn == one.mfvn) << "MF-VN weights differ";
}

// The pool runs every task exactly once per call, over many calls (a worker that missed a
// generation or ran a task twice would show in the counts), and rethrows a task's exception.
TEST(ThreadPool, RunsEachTaskOnceAndRethrows) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.size(), 3);
  // 7 tasks: claimed by a bit each, every thread its own first; 40: claimed in order.
  for (const int count : {7, 40}) {
    std::vector<int> runs(count, 0);
    for (int call = 0; call < 2000; ++call) pool.run(count, [&](int k) { ++runs[k]; });
    for (int k = 0; k < count; ++k) EXPECT_EQ(runs[k], 2000) << "task " << k << " of " << count;
  }
  EXPECT_THROW(pool.run(4,
                        [](int k) {
                          if (k == 2) throw std::runtime_error("task 2");
                        }),
               std::runtime_error);
  int after = 0;
  pool.run(1, [&](int) { ++after; });
  EXPECT_EQ(after, 1) << "the pool works after an exception";
  int begin, end, covered = 0;
  for (int part = 0; part < 3; ++part) {
    ThreadPool::split(200, 3, part, &begin, &end);
    EXPECT_EQ(begin, covered);
    covered = end;
  }
  EXPECT_EQ(covered, 200);
}

// A thread's own tasks are only preferred: task 1 (the worker's) waits for task 3 (also the
// worker's), so when the worker holds task 1 the caller must take task 3 from it. Without that
// the call would wait for the 5 s timeout and fail.
TEST(ThreadPool, AThreadTakesAnotherThreadsTaskThatIsStillUnclaimed) {
  ThreadPool pool(2);
  for (int call = 0; call < 200; ++call) {
    std::atomic<bool> three_ran{false};
    bool timed_out = false;
    pool.run(4, [&](int k) {
      if (k == 3) three_ran.store(true);
      if (k != 1) return;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (!three_ran.load())
        if (std::chrono::steady_clock::now() > deadline) {
          timed_out = true;
          return;
        }
    });
    ASSERT_FALSE(timed_out) << "call " << call << ": task 3 never ran while task 1 waited";
  }
}

}  // namespace
}  // namespace vorbench
