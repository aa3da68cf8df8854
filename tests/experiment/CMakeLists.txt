set(VORBENCH_EXPERIMENT_TESTS scenario_test.cpp motion_scenario_test.cpp compare_test.cpp
                              run_dir_test.cpp live_view_test.cpp state_run_test.cpp
                              paradigm_test.cpp robot_profile_test.cpp stepped_run_test.cpp
                              bode_csv_test.cpp)
if(TARGET vorbench_robot)
  list(APPEND VORBENCH_EXPERIMENT_TESTS import_test.cpp)  # the yarpdatadumper format is robot/'s
endif()
add_executable(experiment_tests ${VORBENCH_EXPERIMENT_TESTS})
target_link_libraries(experiment_tests PRIVATE vorbench_experiment GTest::gtest_main)
target_compile_definitions(experiment_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(experiment_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The plotting scripts (results/plot_run.py, results/plot_batch.py), run by Debian's Python, which
# has python3-matplotlib (a `python3` earlier on PATH may not).
foreach(suite PlotRun PlotErrors PlotBatch RunFigurePanels FigureLayout Helpers)
  add_test(NAME plot_scripts.${suite}
           COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/plot_scripts_test.py" ${suite})
  set_tests_properties(plot_scripts.${suite} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()

# Real-time runs over loopback YARP (recorded and imported; the robot lost mid-run): wall-clock
# bound, run alone.
if(TARGET vorbench_robot)
add_executable(experiment_realtime_tests recorded_session_realtime_test.cpp
                                        server_lost_realtime_test.cpp)
target_link_libraries(experiment_realtime_tests PRIVATE vorbench_experiment GTest::gtest_main)
target_compile_definitions(experiment_realtime_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(experiment_realtime_tests PROPERTIES LABELS realtime RUN_SERIAL TRUE
                     DISCOVERY_TIMEOUT 60)
endif()

# Fault injection on the built binary: kill -9, SIGINT/SIGTERM, a full disk, two writers at once.
add_executable(experiment_fault_tests fault_injection_test.cpp)
target_link_libraries(experiment_fault_tests PRIVATE vorbench_experiment GTest::gtest_main)
target_compile_definitions(experiment_fault_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           VORBENCH_BINARY="$<TARGET_FILE:vorbench>")
add_dependencies(experiment_fault_tests vorbench)
gtest_discover_tests(experiment_fault_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# --save-state / --load-state and `bench --against` through the command line, on the built binary.
add_executable(experiment_cli_tests state_cli_test.cpp bench_cli_test.cpp)
target_link_libraries(experiment_cli_tests PRIVATE vorbench_experiment GTest::gtest_main)
target_compile_definitions(experiment_cli_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           VORBENCH_BINARY="$<TARGET_FILE:vorbench>")
add_dependencies(experiment_cli_tests vorbench)
gtest_discover_tests(experiment_cli_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `vorbench paradigm` and `vorbench sweep-frequency` through the command line, on the built binary.
add_executable(experiment_paradigm_cli_tests paradigm_cli_test.cpp)
target_link_libraries(experiment_paradigm_cli_tests PRIVATE vorbench_experiment GTest::gtest_main)
target_compile_definitions(experiment_paradigm_cli_tests PRIVATE
                           VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           VORBENCH_BINARY="$<TARGET_FILE:vorbench>")
add_dependencies(experiment_paradigm_cli_tests vorbench)
gtest_discover_tests(experiment_paradigm_cli_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `vorbench sweep`: expansion, naming, resume and report (the local executor on the built binary).
add_executable(experiment_sweep_tests sweep_test.cpp)
target_link_libraries(experiment_sweep_tests PRIVATE vorbench_experiment GTest::gtest_main)
target_compile_definitions(experiment_sweep_tests PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           VORBENCH_BINARY="$<TARGET_FILE:vorbench>")
add_dependencies(experiment_sweep_tests vorbench)
gtest_discover_tests(experiment_sweep_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `vorbench sweep --executor slurm` on a real single-node Slurm cluster that the test starts and
# stops itself (as root; it installs slurm-wlm and munge when missing; skipped, 77, otherwise).
# Label slurm: `./vorbench test` (and so .ci/run) runs it; the sanitizer build (-L unit) does not.
add_test(NAME slurm_sweep
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.py"
                 "$<TARGET_FILE:vorbench>")
set_tests_properties(slurm_sweep PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900
                     RUN_SERIAL TRUE)
