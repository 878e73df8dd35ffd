cmake_minimum_required(VERSION 3.25)
project(clothloop VERSION 0.1.0 LANGUAGES CXX)

# clothloop: visually guided cloth flattening in simulation (see docs/, docs/design.md first).
# One library per module, one-way dependencies:
#   core <- sim, render, perception <- planner <- app

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CLOTHLOOP_TESTS "Build the GoogleTest suite" ON)
option(CLOTHLOOP_BENCH "Build the Google Benchmark targets" ON)
option(CLOTHLOOP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CLOTHLOOP_FUZZ "Build the libFuzzer targets (clang; implies the sanitizers)" OFF)
option(CLOTHLOOP_PYTHON "Build the Python module clothloop (python/, docs/python.md) when pybind11 is found" ON)

add_compile_options(-Wall -Wextra)
if(CLOTHLOOP_SANITIZE OR CLOTHLOOP_FUZZ)
  # -fno-sanitize-recover: undefined behaviour ends the process, so a test reports it.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CLOTHLOOP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CLOTHLOOP_FUZZ needs clang (CXX=clang++; scripts/fuzz.sh)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage feedback from every library
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
# imgcodecs and videoio for the tests only: the product reads and writes images with libpng and
# libtiff and encodes videos with libx264 into its own MP4 writer (core/src/image_codecs.h,
# render/src/video.cpp); the tests decode them with OpenCV's videoio (FFmpeg).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(TIFF REQUIRED IMPORTED_TARGET libtiff-4)
pkg_check_modules(X264 REQUIRED IMPORTED_TARGET x264)
# Bullet in double precision: states are saved as doubles and must round-trip exactly.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# Recorded episodes (`--record`, app only): the HDF5 C library (serial build).
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
# It is loaded at run time by the SONAME of the library pkg-config names (app/hdf5_library.h).
find_library(CLOTHLOOP_HDF5_LIBRARY NAMES ${HDF5_LIBRARIES} PATHS ${HDF5_LIBRARY_DIRS} NO_DEFAULT_PATH REQUIRED)
file(REAL_PATH ${CLOTHLOOP_HDF5_LIBRARY} hdf5_library_file)
execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${hdf5_library_file} OUTPUT_VARIABLE hdf5_dynamic_section)
if(NOT hdf5_dynamic_section MATCHES "SONAME +([^ \n]+)")
  message(FATAL_ERROR "no SONAME found in ${hdf5_library_file} (objdump: ${CMAKE_OBJDUMP})")
endif()
set(CLOTHLOOP_HDF5_SONAME ${CMAKE_MATCH_1})
message(STATUS "HDF5 for --record: ${CLOTHLOOP_HDF5_SONAME}")

# The Python module is a shared object that links the static module libraries, so they are
# compiled position-independent; -fno-semantic-interposition keeps GCC inlining across their
# global functions as it does without -fPIC.
# Not in sanitizer builds: an instrumented module cannot load into an uninstrumented interpreter.
if(CLOTHLOOP_SANITIZE OR CLOTHLOOP_FUZZ)
  set(CLOTHLOOP_PYTHON OFF)
endif()
if(CLOTHLOOP_PYTHON)
  # Debian's interpreter, the one python3-numpy and python3-pytest are installed for, even when
  # another python3 comes first on PATH (pass -DPython3_EXECUTABLE=... to choose another).
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    add_compile_options(-fno-semantic-interposition)
  else()
    message(STATUS "clothloop: pybind11 or the Python 3 headers not found, no Python module (scripts/setup.sh installs them)")
    set(CLOTHLOOP_PYTHON OFF)
  endif()
endif()

include(GNUInstallDirs)  # before the modules: their include paths name the install layout
add_subdirectory(core)
add_subdirectory(sim)
foreach(module render perception planner)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(app)

if(CLOTHLOOP_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(CLOTHLOOP_PYTHON)
  add_subdirectory(python)  # after enable_testing(): it registers its pytest suite with CTest
endif()
if(CLOTHLOOP_TESTS OR CLOTHLOOP_FUZZ)
  add_subdirectory(fuzz)  # the fuzz corpora replayed as tests; the fuzzers with CLOTHLOOP_FUZZ
endif()
if(CLOTHLOOP_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# The program, and the libraries with their public headers as the CMake package `clothloop`
# (targets clothloop::core, ::image_io, ::sim, ::render, ::perception, ::planner; see
# docs/design.md "Using clothloop from another CMake project").
install(TARGETS clothloop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
include(cmake/clothloop_package.cmake)
