// The run's vision pipeline as the olive's slip sensor, on the exact ray-cast head: what it hands
// the loop at every step when the flow teaches.
#include "vision/run_vision.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/vision/ray_cast_head.h"

namespace vorbench::vision {
namespace {

// 120 loop steps (2 ms) of a 60 deg/s, 1 Hz head turn with the eyes still, the flow teaching at 30 fps;
// the loop marks steps [mark_from, mark_to) as a quick phase. Returns the slip handed back at
// each step.
std::vector<double> taught_slips(int mark_from, int mark_to,
                                 std::vector<double>* head_deg_s = nullptr) {
  const testing::NoisePlaneScene scene(21);
  testing::RayCastHead head(scene);
  HeadMotion motion = HeadMotion::sinusoid(Plane::kHorizontal, 60.0, 1.0);
  head.start(motion);
  RunVisionOptions o;
  o.error_source = "flow";
  o.trials = 1;
  o.trial_s = 4.0;
  RunVision vision(o, head);
  std::vector<double> out;
  for (long long k = 0; k < 120; ++k) {
    const HeadState st = head.step({}, 0.002);
    if (head_deg_s) head_deg_s->push_back(st.head_velocity_deg_s(Plane::kHorizontal));
    out.push_back(vision.on_step(k, 0, st, 0.0, k >= mark_from && k < mark_to));
  }
  return out;
}

// The step at which frame n (n >= 1) is taken: the first k with floor((k + 1) 0.002 30) = n.
int frame_step(int n) {
  int k = 0;
  while (static_cast<int>(std::floor((k + 1) * 0.002 * 30.0 + 1e-9)) < n) ++k;
  return k;
}

TEST(RunVision, TeachingFromTheFlowHandsTheLoopOnlyWhatTheCameraMeasured) {
  std::vector<double> head;
  const std::vector<double> slips = taught_slips(-1, -1, &head);
  // Before the second frame there is no flow: nothing to teach (not the encoders' slip).
  for (int k = 0; k < frame_step(1); ++k) EXPECT_TRUE(std::isnan(slips[k])) << k;
  // Then frame n's flow, held until frame n + 1: with the eyes still, the head's mean velocity
  // over the frame pair (the eye's translation adds a few percent for a target at 1 m).
  for (int n = 1; frame_step(n + 1) < 120; ++n) {
    double mean = 0;
    const int from = n == 1 ? 0 : frame_step(n - 1) + 1;
    for (int k = from; k <= frame_step(n); ++k) mean += head[k] / (frame_step(n) - from + 1);
    for (int k = frame_step(n); k < frame_step(n + 1); ++k) {
      ASSERT_TRUE(std::isfinite(slips[k])) << k;
      EXPECT_NEAR(slips[k], mean, 0.5 + 0.08 * std::abs(mean)) << "frame " << n << ", step " << k;
      EXPECT_EQ(slips[k], slips[frame_step(n)]) << k;  // held between frames
    }
  }
}

TEST(RunVision, AFramePairSpanningAQuickPhaseTeachesNothing) {
  // A quick phase at steps 40-42: frame 3 is taken at step 49 (frames every 16.7 steps), so the
  // pair (frame 2, frame 3] spans it; that pair's flow is held until frame 4.
  ASSERT_EQ(frame_step(2), 33);
  ASSERT_EQ(frame_step(3), 49);
  const std::vector<double> marked = taught_slips(40, 43);
  const std::vector<double> clear = taught_slips(-1, -1);
  for (int k = 0; k < 120; ++k) {
    if (k >= frame_step(3) && k < frame_step(4)) {
      EXPECT_TRUE(std::isnan(marked[k])) << k;
      EXPECT_TRUE(std::isfinite(clear[k])) << k;
    } else if (std::isfinite(clear[k])) {
      EXPECT_EQ(marked[k], clear[k]) << k;  // the frames around it teach as before
    }
  }
}

// A head whose eye camera sees a flat grey wall: nothing for any flow to track.
class GreyWallHead final : public HeadBackend {
 public:
  std::string name() const override { return "grey-wall"; }
  bool wall_clock() const override { return false; }
  HeadState start(const HeadMotion&) override { return {}; }
  HeadState step(const EyeVelocityCommand&, double dt_s) override {
    t_s_ += dt_s;
    HeadState s;
    s.t_s = t_s_;
    return s;
  }
  void stop() override {}
  bool capture(Camera camera, CameraFrame* frame) override {
    if (camera != Camera::kLeftEye) return false;
    frame->t_s = t_s_;
    frame->width = 320;
    frame->height = 240;
    frame->fx_px = frame->fy_px = 257.0;
    frame->cx_px = 159.5;
    frame->cy_px = 119.5;
    frame->rgb.assign(320 * 240 * 3, 128);
    return true;
  }

 private:
  double t_s_ = 0.0;
};

TEST(RunVision, AFlowThatCannotSeeTeachesNothingAndTheRunSaysSo) {
  // DIS returns a "valid" zero on a textureless image (every sample finite): without the
  // confidence gate the olive would be taught that the slip is 0.
  for (const double min_confidence : {0.5, 0.0}) {
    GreyWallHead head;
    RunVisionOptions o;
    o.error_source = "flow";
    o.flow_method = "dis";
    o.min_confidence = min_confidence;
    RunVision vision(o, head);
    int finite = 0;
    for (long long k = 0; k < 200; ++k)
      finite += std::isfinite(vision.on_step(k, 0, head.step({}, 0.002), 0.0)) ? 1 : 0;
    const auto& n = vision.teaching_counts();
    EXPECT_EQ(n.frames, 12);  // frames 0-12 in 0.4 s at 30 fps: 12 pairs
    if (min_confidence > 0) {
      EXPECT_EQ(finite, 0);
      EXPECT_EQ(n.blind, n.frames);
      EXPECT_NE(vision.teaching_warning().find("could not see on 12 of 12"), std::string::npos)
          << vision.teaching_warning();
    } else {
      EXPECT_GT(finite, 150);
      EXPECT_EQ(n.blind, 0);
      EXPECT_EQ(vision.teaching_warning(), "");
    }
  }
}

}  // namespace
}  // namespace vorbench::vision
