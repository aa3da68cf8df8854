include(GoogleTest)
# One folder per module; each defines its test executables and labels them `unit` or `long`.
# A module left out of the build leaves out its tests.
foreach(module common engine experiment models sim vision robot)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt" AND TARGET vorbench_${module})
    add_subdirectory(${module})
  endif()
endforeach()

# The documentation against the repository and the program: every documented command and flag
# exists in `vorbench ... --help`, every link and path resolves, no outside reference.
# A build that leaves out a module leaves out its commands and its folder, which the docs, the
# layout table and the bad-input catalogue describe: these three are checked in full builds only.
if(TARGET vorbench_sim AND TARGET vorbench_vision AND TARGET vorbench_robot AND TARGET vorbench_models)
add_test(NAME docs_check
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/docs_check.py ${CMAKE_SOURCE_DIR}
                 $<TARGET_FILE:vorbench>)
set_tests_properties(docs_check PROPERTIES LABELS unit)

# The module layout of DEVELOPERS.md: every #include inside it, and the table matching the script.
add_test(NAME layout_check COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/layout_check.py ${CMAKE_SOURCE_DIR})
set_tests_properties(layout_check PROPERTIES LABELS unit)

# The catalogue of bad inputs (tests/bad_inputs/catalogue.json): every one refused with a
# message naming the file, line or key and the fix, and a non-zero exit (DEVELOPERS.md, Bad input).
add_test(NAME bad_inputs
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/bad_inputs/run_catalogue.py
                 $<TARGET_FILE:vorbench> ${CMAKE_SOURCE_DIR}/tests/bad_inputs/catalogue.json)
set_tests_properties(bad_inputs PROPERTIES LABELS unit)
endif()

# The results page (`vorbench report`) in headless Chromium: a 2-scenario, 3-trial batch, its
# page's summary table, images and links; a screenshot into test_artefacts/. Installs chromium
# when missing and run as root, else skipped (exit 77).
add_test(NAME report_browser
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/report_browser_test.py
                 $<TARGET_FILE:vorbench> ${CMAKE_BINARY_DIR}/test_artefacts)
set_tests_properties(report_browser PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 900)

# The live view in headless Chromium during a real-time run: the page's trial counter advances
# (label realtime: the run is paced by the wall clock). Skipped without chromium (exit 77).
add_test(NAME live_browser
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/live_browser_test.py
                 $<TARGET_FILE:vorbench> ${CMAKE_BINARY_DIR}/test_artefacts)
set_tests_properties(live_browser PROPERTIES LABELS realtime SKIP_RETURN_CODE 77 TIMEOUT 600)

# The optical flow's latency as the loop's sensor: `vorbench flowcheck --sensor` on the MuJoCo
# head, steps of head velocity and a sinusoid at 30 and 60 fps, against the latency the frame
# period implies (tests/flow_latency_test.py).
if(TARGET vorbench_sim AND TARGET vorbench_vision)
add_test(NAME flow_latency
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/flow_latency_test.py $<TARGET_FILE:vorbench>)
# Mesa's OSMesa never frees its framebuffer records (sim/lsan_osmesa.supp): the sanitizer build.
set_tests_properties(flow_latency PROPERTIES LABELS unit TIMEOUT 600
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/sim/lsan_osmesa.supp")
# A flow-taught run learns, and its video shows the measured beside the true slip
# (tests/flow_taught_test.py).
add_test(NAME flow_taught
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/flow_taught_test.py $<TARGET_FILE:vorbench>
                 ${CMAKE_CURRENT_BINARY_DIR}/flow_taught)
set_tests_properties(flow_taught PROPERTIES LABELS unit TIMEOUT 900
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/sim/lsan_osmesa.supp")
# The flow against the target's texture and the eye's view over the gaze range: `vorbench
# flowcheck --coverage` against the target's geometry and the camera's field of view, and
# `--sensor --texture noise,uniform` (tests/flow_texture_coverage_test.py).
if(TARGET vorbench_models)
add_test(NAME flow_texture_coverage
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/flow_texture_coverage_test.py
                 $<TARGET_FILE:vorbench>)
set_tests_properties(flow_texture_coverage PROPERTIES LABELS unit TIMEOUT 900
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/sim/lsan_osmesa.supp")
endif()
endif()

# The official iCub head (robotology icub-models, found through VORBENCH_ICUB_MODELS; not part of
# the project): model build --urdf, both eyes' snapshots, a 40-trial h150 run with --backend sim
# --model whose MAE falls. Skipped (exit 77) when the variable is not set.
if(TARGET vorbench_sim AND TARGET vorbench_models)
add_test(NAME icub_models_run
         COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/icub_models_run_test.py
                 $<TARGET_FILE:vorbench> ${CMAKE_BINARY_DIR}/test_artefacts/icub_models_run)
set_tests_properties(icub_models_run PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 900
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/sim/lsan_osmesa.supp")
endif()
