cmake_minimum_required(VERSION 3.25)
project(vorbench LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(VORBENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VORBENCH_NATIVE_ISA "Compile for x86-64-v4 (AVX-512) or v3 (AVX2, FMA) when the CPU has it" ON)

add_compile_options(-Wall -Wextra -Werror)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
if(VORBENCH_NATIVE_ISA AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=x86-64-v3 VORBENCH_HAS_V3)
  file(READ /proc/cpuinfo VORBENCH_CPUINFO LIMIT 20000)
  check_cxx_compiler_flag(-march=x86-64-v4 VORBENCH_HAS_V4)
  if(VORBENCH_HAS_V4 AND VORBENCH_CPUINFO MATCHES "avx512f" AND VORBENCH_CPUINFO MATCHES "avx512bw"
     AND VORBENCH_CPUINFO MATCHES "avx512dq" AND VORBENCH_CPUINFO MATCHES "avx512vl")
    # AVX-512: the per-cell loops of engine/ run 8 doubles at a time (bench: ~1.2x over AVX2).
    # GCC 12 reports a false -Wmaybe-uninitialized inside its own AVX-512 intrinsics as Eigen's
    # matrix kernels use them; that one warning is not an error here.
    add_compile_options(-march=x86-64-v4 -mprefer-vector-width=512 -Wno-error=maybe-uninitialized
                        -Wno-maybe-uninitialized)
  elseif(VORBENCH_HAS_V3 AND VORBENCH_CPUINFO MATCHES "avx2" AND VORBENCH_CPUINFO MATCHES " fma ")
    add_compile_options(-march=x86-64-v3)
  endif()
endif()
if(VORBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The Python package (python/) links the module libraries into a shared extension, so they are
# position-independent when it is built; the program links the very same objects, which keeps
# the package's runs bitwise those of the command line. -fno-semantic-interposition lets the
# compiler inline within a library as it does without -fPIC. Sanitizer builds leave the package
# out: an instrumented extension does not load into an uninstrumented interpreter.
set(VORBENCH_PYTHON OFF)
if(NOT VORBENCH_SANITIZE AND EXISTS "${CMAKE_SOURCE_DIR}/python/CMakeLists.txt")
  # Debian's interpreter, which has numpy and matplotlib (another python3 may come first on PATH).
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module NumPy)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    set(VORBENCH_PYTHON ON)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    add_compile_options(-fno-semantic-interposition)
  else()
    message(STATUS "vorbench: the Python package is left out (needs pybind11-dev, python3-dev, python3-numpy)")
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
enable_testing()

# Where the program finds its data files (scenarios, models, plotting scripts) by default.
set(VORBENCH_SOURCE_DIR "${CMAKE_SOURCE_DIR}")

# The modules, lower layers first (DEVELOPERS.md). engine/ and common/ are always built; the others
# are optional: a module whose folder is absent is left out, and so are the commands that need it.
add_subdirectory(common)
add_subdirectory(engine)
foreach(module models sim vision robot experiment)
  if(EXISTS "${CMAKE_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(apps)
if(VORBENCH_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(tests)
