// `vorbench model build [--out DIR] [...]`: generates the iCub head's meshes and target texture
// and writes its MJCF (the build does the same into build/models/icub_head); with --urdf, builds
// the head of another URDF, e.g. an icub-models robot (docs/model.md#the-official-icub-model).
#include <filesystem>
#include <iostream>
#include <sstream>

#include "apps/command.h"
#include "models/mjcf_builder.h"

namespace vorbench::app {
namespace {

const vorbench::app::CommandRegistration kModel{
    "50-model", [](CLI::App& app) {
      auto* model = app.add_subcommand("model", "Build the simulated iCub head model (MJCF)");
      model->require_subcommand(1);
      auto* build = model->add_subcommand("build", "Generate meshes and texture, write the MJCF");
      struct Args {
        std::string out = "results/model";
        std::string urdf;
        std::vector<std::string> joints;
        vorbench::models::ModelBuildOptions options;
      };
      auto args = std::make_shared<Args>();
      build->add_option("--out", args->out, "Output folder")->capture_default_str();
      build->add_option("--urdf", args->urdf,
                        "URDF to build (default: models/icub_head.urdf with generated meshes)");
      build->add_option("--package-root", args->options.package_root,
                        "Folder that package://NAME/ and relative mesh paths resolve to (default: "
                        "the URDF's ancestor folder holding the mesh, then ROS_PACKAGE_PATH, "
                        "GAZEBO_MODEL_PATH, GZ_SIM_RESOURCE_PATH, AMENT_PREFIX_PATH/share)");
      build
          ->add_option("--joints", args->joints,
                       "The URDF's names of neck pitch, roll, yaw, eyes tilt, left and right eye "
                       "pan (default neck_pitch,neck_roll,neck_yaw,eyes_tilt,l_eye_pan,r_eye_pan; "
                       "a missing NAME is also tried as NAME_joint, the icub-models spelling)")
          ->delimiter(',')
          ->expected(6);
      build
          ->add_option("--camera-source", args->options.camera_source,
                       "Eye cameras from the camera links (link), the URDF's Gazebo camera "
                       "sensors on the eye links (sensor), or the links when present (auto)")
          ->check(CLI::IsMember({"auto", "link", "sensor"}))
          ->capture_default_str();
      build
          ->add_option("--left-camera-link", args->options.left_camera_link,
                       "Left eye camera link (iKin eye frame: +z forward, y down)")
          ->capture_default_str();
      build
          ->add_option("--right-camera-link", args->options.right_camera_link,
                       "Right eye camera link")
          ->capture_default_str();
      build->add_option("--imu-link", args->options.imu_link, "Link carrying the head IMU")
          ->capture_default_str();
      build->add_option("--imu-sensor", args->options.imu_sensor,
                        "Gazebo IMU sensor on --imu-link that places the IMU (default: the first)");
      build
          ->add_option("--servo-feedforward", args->options.servo_feedforward,
                       "The head servos add the URDF joint damping torque at the commanded "
                       "velocity, the eye servos also gravity (auto: for icub-models URDFs)")
          ->check(CLI::IsMember({"auto", "on", "off"}))
          ->capture_default_str();
      build
          ->add_option("--fovy", args->options.eye_fovy_deg,
                       "Eye camera vertical field of view, deg (cameras on links)")
          ->capture_default_str();
      build->add_option("--width", args->options.eye_width_px, "Eye image width, px (links)")
          ->capture_default_str();
      build->add_option("--height", args->options.eye_height_px, "Eye image height, px (links)")
          ->capture_default_str();
      build->add_option("--seed", args->options.texture_seed, "Seed of the target's noise texture")
          ->capture_default_str();
      build->callback([args] {
        auto options = args->options;
        options.out_dir = args->out;
        options.urdf_path = args->urdf;
        if (!args->joints.empty()) {
          options.neck_joints.assign(args->joints.begin(), args->joints.begin() + 3);
          options.eye_joints.assign(args->joints.begin() + 3, args->joints.end());
          options.auto_joint_names = false;
        }
        const auto result = vorbench::models::build_icub_head_model(VORBENCH_SOURCE_DIR, options);
        if (!args->urdf.empty()) {
          for (const auto& line : result.report) std::cout << "  " << line << "\n";
        }
        std::cout << "wrote " << result.mjcf_path << " (" << result.files_written.size()
                  << " files)\n";
      });
    }};

}  // namespace
}  // namespace vorbench::app
