file(GLOB VORBENCH_SIM_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp")
add_executable(sim_tests ${VORBENCH_SIM_TESTS})
# The official-model tests read the URDF on their own with TinyXML and load the MJCF with MuJoCo
# (icub_models_test.cpp).
find_package(mujoco REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
target_link_libraries(sim_tests PRIVATE vorbench_sim vorbench_models Eigen3::Eigen PkgConfig::TINYXML
  mujoco::mujoco GTest::gtest_main)
# Mesa's OSMesa never frees its framebuffer records (sim/lsan_osmesa.supp).
gtest_discover_tests(sim_tests PROPERTIES LABELS unit
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/sim/lsan_osmesa.supp"
  DISCOVERY_TIMEOUT 60)

# Google Benchmark of physics steps and eye frames (not part of ctest).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(sim_gbench sim_gbench.cpp)
  target_link_libraries(sim_gbench PRIVATE vorbench_sim benchmark::benchmark)
endif()
