# models/: the iCub head URDF, its procedurally generated meshes and the URDF -> MJCF builder.
find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(CONSOLE_BRIDGE REQUIRED IMPORTED_TARGET console_bridge)
# The Gazebo <sensor> blocks of a URDF (urdfdom skips them); urdfdom itself parses with TinyXML.
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
find_package(assimp REQUIRED)

add_library(vorbench_models STATIC
  mesh_generator.cpp mjcf_builder.cpp noise_texture.cpp png_writer.cpp)
target_include_directories(vorbench_models PUBLIC "${CMAKE_SOURCE_DIR}")
target_link_libraries(vorbench_models
  PUBLIC vorbench_common
  PRIVATE PkgConfig::URDFDOM PkgConfig::CONSOLE_BRIDGE PkgConfig::TINYXML assimp::assimp Eigen3::Eigen)

add_executable(vorbench_model_tool model_tool_main.cpp)
target_link_libraries(vorbench_model_tool PRIVATE vorbench_models)

# The model the simulation loads by default, built into the build tree.
set(VORBENCH_ICUB_MODEL_DIR "${CMAKE_BINARY_DIR}/models/icub_head" CACHE INTERNAL "")
set(VORBENCH_ICUB_MJCF "${VORBENCH_ICUB_MODEL_DIR}/vorbench_icub_head.xml" CACHE INTERNAL "")
add_custom_command(
  OUTPUT "${VORBENCH_ICUB_MJCF}"
  COMMAND vorbench_model_tool "${CMAKE_SOURCE_DIR}" "${VORBENCH_ICUB_MODEL_DIR}"
  DEPENDS vorbench_model_tool "${CMAKE_CURRENT_SOURCE_DIR}/icub_head.urdf"
  COMMENT "Building the iCub head MJCF"
  VERBATIM)
add_custom_target(vorbench_icub_model ALL DEPENDS "${VORBENCH_ICUB_MJCF}")
