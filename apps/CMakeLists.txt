# apps/: the `vorbench` program: main.cpp and one cmd_<name>.cpp per command group. Each command
# file names the modules it needs below; a command whose module is not built is left out.
find_package(CLI11 REQUIRED)

# command file -> the module libraries it needs (besides engine, common and experiment).
set(VORBENCH_COMMAND_NEEDS
    "cmd_sim:vorbench_sim"
    "cmd_snapshot:vorbench_sim,vorbench_models"
    "cmd_flowcheck:vorbench_sim,vorbench_vision,vorbench_models"
    "cmd_model:vorbench_models"
    "cmd_import:vorbench_robot"
    "cmd_robot_backend:vorbench_robot"
    "cmd_robot_check:vorbench_robot"
    "cmd_serve:vorbench_robot")

file(GLOB VORBENCH_COMMAND_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp")
set(VORBENCH_COMMAND_LIBRARIES "")
foreach(entry ${VORBENCH_COMMAND_NEEDS})
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 command)
  list(GET parts 1 needs)
  string(REPLACE "," ";" needs "${needs}")
  foreach(lib ${needs})
    if(NOT TARGET ${lib})
      list(FILTER VORBENCH_COMMAND_SOURCES EXCLUDE REGEX "/${command}\\.cpp$")
      message(STATUS "vorbench: ${command} left out (${lib} is not built)")
      break()
    endif()
    list(APPEND VORBENCH_COMMAND_LIBRARIES ${lib})
  endforeach()
endforeach()
list(REMOVE_DUPLICATES VORBENCH_COMMAND_LIBRARIES)

add_executable(vorbench main.cpp process.cpp ${VORBENCH_COMMAND_SOURCES})
target_include_directories(vorbench PRIVATE "${CMAKE_SOURCE_DIR}")
target_link_libraries(vorbench PRIVATE vorbench_experiment vorbench_engine vorbench_common
                      ${VORBENCH_COMMAND_LIBRARIES} CLI11::CLI11 Threads::Threads)
target_compile_definitions(vorbench PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
