// Retinal slip from optical flow: the angular velocity of the scene across the eye camera's
// image, measured from two consecutive frames with the camera's pinhole intrinsics.
//
// Conversion: a flow vector (u, v) at pixel (x, y) is turned into angles per pixel,
//   d_azimuth   = atan((x + u - cx) / fx) - atan((x - cx) / fx)
//   d_elevation = atan((y + v - cy) / fy) - atan((y - cy) / fy),
// which is exact for a rotation about the camera's vertical (resp. horizontal) axis at every pixel,
// whereas atan(mean u / f) reads ~8% high at 320x240, fovy 50. The aggregate is the median over the
// central part of the image, which ignores the few vectors a method gets wrong.
//
// Sign convention (the camera's frame, independent of any robot's joint signs): the slip is the
// angular velocity of the camera relative to the scene that the flow implies (the gaze velocity
// for a distant scene), with
//   horizontal_deg_s > 0 when the camera turns toward the image's +x (right): the scene flows left;
//   vertical_deg_s   > 0 when the camera turns toward the image's -y (up): the scene flows down.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/head_backend.h"

namespace vorbench::vision {

enum class FlowMethod {
  kLucasKanade,  // sparse: goodFeaturesToTrack + pyramidal Lucas-Kanade (default)
  kDis,          // dense inverse search (OpenCV DISOpticalFlow)
  kFarneback,    // dense polynomial expansion, tuned for ~22 px/frame (150 deg/s at 30 fps)
};

// "lk", "dis", "farneback".
const char* flow_method_name(FlowMethod method);
// Inverse of flow_method_name; throws std::invalid_argument naming the choices.
FlowMethod parse_flow_method(const std::string& name);
// Every method, default first.
const std::vector<FlowMethod>& all_flow_methods();

struct SlipOptions {
  FlowMethod method = FlowMethod::kLucasKanade;
  // Width and height fraction of the centred region the aggregate (and the features) come from.
  double central_fraction = 0.8;

  // Lucas-Kanade.
  int lk_max_features = 300;
  int lk_window_px = 21;
  int lk_pyramid_levels = 3;  // levels above the base: tracks ~20 px * 2^levels displacements
  // A feature is kept only when tracking it back lands within this many pixels of where it
  // started (forward-backward check), which drops features lost at occlusions or image borders.
  double lk_forward_backward_max_px = 1.0;

  // Dense methods: spacing of the flow samples that enter the median.
  int dense_sample_step_px = 4;
  // Spacing of the dense flow vectors returned for drawing.
  int dense_draw_step_px = 16;

  // Confidence (SlipMeasurement::confidence). The image offers texture where a cell of
  // texture_cell_px x texture_cell_px pixels of the earlier frame's grey image (about the LK
  // window) has a standard deviation of texture_min_sd grey levels or more. Measured on the
  // MuJoCo eye at 320x240 (`vorbench flowcheck --sensor --texture ...`): the default noise 1.00
  // of the cells, the coarse 0.95, the faint (one grey level) 0.01, the uniform 0.
  int texture_cell_px = 16;
  double texture_min_sd = 1.0;
  // A vector agrees with the median when each angular component lies within this many pixels'
  // angle plus this fraction of the median's magnitude of the median's.
  double agreement_tolerance_px = 1.0;
  double agreement_tolerance_fraction = 0.2;
  // Dense methods: a frame difference (mean |later - earlier| over the central region) below
  // this many grey levels shows no motion to explain (explained = 1).
  double explained_min_difference = 0.5;
  // LK: this many kept features (forward-backward agreed) give full support; fewer scale it down.
  int lk_features_for_full_support = 75;
};

// One flow vector: start (x_px, y_px) in the earlier frame, displacement (dx_px, dy_px) to the
// later frame, in pixels.
struct FlowVector {
  float x_px = 0, y_px = 0;
  float dx_px = 0, dy_px = 0;
};

struct SlipMeasurement {
  double t_s = 0.0;   // the later frame's time
  double dt_s = 0.0;  // time between the two frames
  // Slip in deg/s (sign convention at the top of this file). NaN when no vector was usable
  // (vectors_used == 0), e.g. a textureless image.
  double horizontal_deg_s = 0.0;
  double vertical_deg_s = 0.0;
  int vectors_used = 0;  // flow vectors in the median
  // How far the frame's slip can be trusted, in [0, 1], from what the image offers (0 when not
  // valid()): texture_fraction x support x agreement x explained.
  double confidence = 0.0;
  // Fraction of the central region's cells with texture (SlipOptions::texture_min_sd).
  double texture_fraction = 0.0;
  // LK: kept features / lk_features_for_full_support (at most 1); dense: finite samples / samples.
  double support = 0.0;
  // Fraction of the vectors in the median that agree with it (SlipOptions::agreement_*).
  double agreement = 0.0;
  // Dense methods: the part of the frame difference the flow explains, 1 - mean |earlier -
  // later warped back by the flow| / mean |earlier - later| over the central region, in [0, 1]
  // (a flow stuck at zero on a moving image explains nothing); LK: 1 (its forward-backward check
  // drops the vectors that do not explain the image).
  double explained = 0.0;
  int features_asked = 0;  // LK: features found to track; dense: samples in the region
  // Vectors for drawing: every tracked feature (LK) or a grid (dense), central region only.
  std::vector<FlowVector> flow;

  bool valid() const { return vectors_used > 0; }
  // Slip of one plane of the head-backend interface, in this camera's sign convention.
  double slip_deg_s(Plane plane) const {
    return plane == Plane::kHorizontal ? horizontal_deg_s : vertical_deg_s;
  }
};

// Measures slip between consecutive frames. Holds the method's state (the DIS object, the last
// frame for push()), so use one estimator per camera stream; not thread-safe.
class RetinalSlipEstimator {
 public:
  explicit RetinalSlipEstimator(const SlipOptions& options = {});
  ~RetinalSlipEstimator();
  RetinalSlipEstimator(RetinalSlipEstimator&&) noexcept;
  RetinalSlipEstimator& operator=(RetinalSlipEstimator&&) noexcept;

  const SlipOptions& options() const { return options_; }

  // Slip from `earlier` to `later`. Throws std::invalid_argument when a frame is empty, its
  // pixel buffer does not match width x height x 3, its intrinsics are not positive, the two
  // frames differ in size or intrinsics, or later.t_s <= earlier.t_s.
  SlipMeasurement measure(const CameraFrame& earlier, const CameraFrame& later);

  // Streaming form: slip from the previously pushed frame to `frame`; nothing for the first
  // frame after construction or reset(). Same errors as measure().
  std::optional<SlipMeasurement> push(const CameraFrame& frame);
  void reset();

 private:
  struct State;
  SlipOptions options_;
  std::unique_ptr<State> state_;
};

// Fraction of the centred region (central_fraction of width and height) covered by cells of
// cell_px x cell_px pixels whose grey standard deviation is min_sd grey levels or more: the part
// of the image where the flow finds texture. Same errors as check_camera_frame.
double textured_fraction(const CameraFrame& frame, double central_fraction, int cell_px,
                         double min_sd);

// Throws std::invalid_argument (message names `what`, the field and the fix) unless `frame` is a
// usable image: positive size, rgb.size() == width * height * 3, positive focal lengths.
void check_camera_frame(const CameraFrame& frame, const std::string& what);

}  // namespace vorbench::vision
