// The compiled MuJoCo model against the iKin DH chain, and the backend's sign conventions against
// MuJoCo's ground-truth camera motion.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "models/mjcf_builder.h"
#include "sim/sim_backend.h"
#include "tests/sim/icub_dh.h"

namespace vorbench::sim {
namespace {

using test::kDeg;

double root_height() { return models::ModelBuildOptions{}.root_height_m; }

class SimKinematics : public ::testing::Test {
 protected:
  SimBackend backend_{SimBackendOptions{}};
};

TEST_F(SimKinematics, EyeCameraPosesEqualDhForwardKinematics) {
  // pitch roll yaw tilt version vergence, deg (backend convention)
  const std::array<double, 6> configs[] = {{0, 0, 0, 0, 0, 0},          {10, 0, 0, 0, 0, 0},
                                           {0, 0, 20, 0, 0, 0},         {0, 15, 0, 0, 0, 0},
                                           {0, 0, 0, 12, 0, 0},         {0, 0, 0, 0, -25, 0},
                                           {-20, 10, -30, -15, 20, 30}, {15, -12, 40, 25, -28, 10}};
  for (const auto& q : configs) {
    backend_.set_joints_deg(q);
    for (const bool left : {true, false}) {
      const Eigen::Matrix4d expected =
          test::sim_eye_in_world(left, q[0], q[1], q[2], q[3], q[4], q[5], root_height());
      const CameraGroundTruth g =
          backend_.camera_ground_truth(left ? Camera::kLeftEye : Camera::kRightEye);
      const Eigen::Vector3d position(g.position_m.data());
      const Eigen::Matrix3d rotation =
          Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
              g.rotation_world_from_camera.data());
      const double position_error_m = (position - expected.block<3, 1>(0, 3)).norm();
      const double angle_error_deg =
          Eigen::AngleAxisd(rotation.transpose() * expected.block<3, 3>(0, 0)).angle() / kDeg;
      EXPECT_LT(position_error_m, 1e-3)
          << (left ? "left" : "right") << " eye, joints " << q[0] << " " << q[1] << " " << q[2]
          << " " << q[3] << " " << q[4] << " " << q[5];
      EXPECT_LT(angle_error_deg, 0.1)
          << (left ? "left" : "right") << " eye, joints " << q[0] << " " << q[1] << " " << q[2]
          << " " << q[3] << " " << q[4] << " " << q[5];
    }
  }
}

TEST_F(SimKinematics, EyesAreWhereTheReferenceSaysAtZero) {
  backend_.set_joints_deg({0, 0, 0, 0, 0, 0});
  const auto l = backend_.camera_ground_truth(Camera::kLeftEye);
  const auto r = backend_.camera_ground_truth(Camera::kRightEye);
  EXPECT_NEAR(r.position_m[1] - l.position_m[1], 0.068, 1e-6);  // baseline
  // ~0.051 m in front of and ~0.092 m above the neck pitch axis (x -0.0055, z 0.2553 in root).
  EXPECT_NEAR(-(l.position_m[0] - -0.0055), 0.051, 0.001);
  EXPECT_NEAR(l.position_m[2] - root_height() - 0.2553, 0.0915, 0.001);
  // Looking forward (-x of the iCub root frame).
  EXPECT_NEAR(l.rotation_world_from_camera[2], -1.0, 1e-9);
}

TEST_F(SimKinematics, SlipIsHeadPlusEyeVelocityInBothPlanes) {
  // The engine's convention: camera angular velocity in a plane = head + eye velocity, measured
  // by MuJoCo about the world axis (horizontal: positive = to the right = about -z; vertical:
  // positive = up = about +y, the iCub root frame's y pointing right).
  for (const Plane plane : {Plane::kHorizontal, Plane::kVertical}) {
    backend_.start(HeadMotion::sinusoid(plane, 100.0, 1.0));
    HeadState s;
    EyeVelocityCommand command;
    for (int i = 0; i < 300; ++i) {
      // Eyes at 40% of counter-rotation plus a constant drift, so head + eye is far from zero.
      const double eye = -0.4 * s.head_velocity_deg_s(plane) + 15.0;
      command =
          plane == Plane::kHorizontal ? EyeVelocityCommand{eye, 0.0} : EyeVelocityCommand{0.0, eye};
      s = backend_.step(command, 0.001);
      if (i < 250) continue;
      const auto g = backend_.camera_ground_truth(Camera::kLeftEye);
      const double measured_deg_s = plane == Plane::kHorizontal
                                        ? -g.angular_velocity_world_rad_s[2] / kDeg
                                        : g.angular_velocity_world_rad_s[1] / kDeg;
      const double head = s.head_velocity_deg_s(plane), eye_v = s.eye_velocity_deg_s(plane);
      EXPECT_NEAR(measured_deg_s, head + eye_v, 0.02 * std::fabs(head) + 0.5)
          << plane_name(plane) << " t " << s.t_s;
      EXPECT_GT(std::fabs(head), 20.0);
    }
  }
}

TEST_F(SimKinematics, GyroMeasuresTheHeadVelocityInTheEngineConvention) {
  for (const Plane plane : {Plane::kHorizontal, Plane::kVertical}) {
    backend_.start(HeadMotion::sinusoid(plane, 150.0, 1.0));
    const int axis = plane == Plane::kHorizontal ? 2 : 0;
    double max_error = 0, max_speed = 0;
    for (int i = 0; i < 500; ++i) {
      const HeadState s = backend_.step({}, 0.001);
      max_error = std::max(max_error, std::fabs(s.gyro_deg_s[axis] - s.neck_vel_deg_s[axis]));
      max_speed = std::max(max_speed, std::fabs(s.gyro_deg_s[axis]));
    }
    EXPECT_LT(max_error, 1e-6) << plane_name(plane);  // one rigid body: the same velocity
    EXPECT_GT(max_speed, 140.0) << plane_name(plane);
  }
}

TEST(SimBackendInput, BadInputGetsClearErrors) {
  SimBackendOptions missing;
  missing.model_path = "/nonexistent/head.xml";
  try {
    SimBackend backend(missing);
    FAIL() << "a missing model was accepted";
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/head.xml"), std::string::npos) << e.what();
  }
  SimBackendOptions bad_dt;
  bad_dt.physics_dt_s = 0.02;
  EXPECT_THROW(SimBackend{bad_dt}, SimError);

  SimBackend backend{SimBackendOptions{}};
  backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 50.0, 1.0));
  EXPECT_THROW(backend.step({}, 0.0015), std::invalid_argument);
  EXPECT_NO_THROW(backend.step({}, 0.003));
  EXPECT_NEAR(backend.time_s(), 0.003, 1e-12);
  EXPECT_THROW(backend.set_joints_deg({0, 0, 60, 0, 0, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace vorbench::sim
