add_executable(apps_tests scenario_test.cpp compare_test.cpp import_test.cpp)
target_link_libraries(apps_tests PRIVATE vorbench_cli GTest::gtest_main)
target_compile_definitions(apps_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(apps_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The plotting scripts (results/plot_run.py, results/plot_batch.py), run by Debian's Python, which
# has python3-matplotlib (a `python3` earlier on PATH may not).
foreach(suite PlotRun PlotErrors PlotBatch)
  add_test(NAME plot_scripts.${suite}
           COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/plot_scripts_test.py" ${suite})
  set_tests_properties(plot_scripts.${suite} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()

# A real-time run over loopback YARP, recorded and imported: wall-clock bound, run alone.
add_executable(apps_realtime_tests recorded_session_realtime_test.cpp)
target_link_libraries(apps_realtime_tests PRIVATE vorbench_cli GTest::gtest_main)
target_compile_definitions(apps_realtime_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(apps_realtime_tests PROPERTIES LABELS realtime RUN_SERIAL TRUE
                     DISCOVERY_TIMEOUT 60)
