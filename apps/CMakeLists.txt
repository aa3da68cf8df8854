find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)

# Everything of the command line that is not a command (scenario files, ...) is a library, so
# tests link the same code the program runs.
file(GLOB VORBENCH_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(FILTER VORBENCH_CLI_SOURCES EXCLUDE REGEX "/(main|cmd_[^/]*)\\.cpp$")
add_library(vorbench_cli STATIC ${VORBENCH_CLI_SOURCES})
target_include_directories(vorbench_cli PUBLIC "${CMAKE_SOURCE_DIR}")
target_link_libraries(vorbench_cli PUBLIC vorbench_engine vorbench_vision vorbench_robot yaml-cpp)

file(GLOB VORBENCH_COMMAND_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp")
add_executable(vorbench main.cpp ${VORBENCH_COMMAND_SOURCES})
target_include_directories(vorbench PRIVATE "${CMAKE_SOURCE_DIR}")
target_link_libraries(vorbench PRIVATE vorbench_cli vorbench_engine CLI11::CLI11 Threads::Threads)
foreach(lib vorbench_experiment vorbench_models vorbench_sim vorbench_vision vorbench_robot)
  if(TARGET ${lib})
    target_link_libraries(vorbench PRIVATE ${lib})
  endif()
endforeach()
target_compile_definitions(vorbench PRIVATE VORBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
