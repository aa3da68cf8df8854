file(GLOB VORBENCH_ROBOT_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp")
add_executable(robot_tests ${VORBENCH_ROBOT_TESTS})
target_link_libraries(robot_tests PRIVATE vorbench_robot Eigen3::Eigen GTest::gtest_main)
gtest_discover_tests(robot_tests PROPERTIES LABELS unit TIMEOUT 30 DISCOVERY_TIMEOUT 60)
