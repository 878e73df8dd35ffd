# The `clothloop` program: wires sim, render, perception and planner together.

# The default scene's calibration is compiled in, like the scene itself.
set(default_calibration ${PROJECT_SOURCE_DIR}/scenes/default.calibration.json)
set(generated ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${generated}/default_calibration_json.h
  COMMAND ${CMAKE_COMMAND} -DINPUT=${default_calibration} -DOUTPUT=${generated}/default_calibration_json.h
          -DNAME=kDefaultCalibrationJson -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${default_calibration} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding scenes/default.calibration.json")

# Everything but main() is a library, so tests can call the episode and benchmark code.
add_library(clothloop_app STATIC
  bench_command.cpp
  bench_statistics.cpp
  benchmark_tables.cpp
  calibration_io.cpp
  common_options.cpp
  compare_command.cpp
  crumpling.cpp
  depth_camera.cpp
  episode.cpp
  episode_log.cpp
  episode_recorder.cpp
  hdf5_library.cpp
  lookahead.cpp
  physical_checks_json.cpp
  pull_outcome.cpp
  flatten_commands.cpp
  perceive_command.cpp
  plots.cpp
  process_pool.cpp
  render_command.cpp
  report.cpp
  scene_perception.cpp
  method_variants.cpp
  shards.cpp
  sim_commands.cpp
  slurm.cpp
  statistics.cpp
  suite_command.cpp
  ${generated}/default_calibration_json.h)
target_include_directories(clothloop_app PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${generated})
find_package(Threads REQUIRED)  # the look-ahead's candidate threads
target_link_libraries(clothloop_app PUBLIC
  Threads::Threads clothloop_planner clothloop_perception clothloop_render clothloop_sim clothloop_image_io clothloop_core
  opencv_imgproc nlohmann_json::nlohmann_json CLI11::CLI11 spdlog::spdlog fmt::fmt ${CMAKE_DL_LIBS})
# HDF5 is loaded by --record when a recording starts (app/hdf5_library.h), not linked: its
# headers here, its SONAME for dlopen.
target_include_directories(clothloop_app PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(clothloop_app PRIVATE CLOTHLOOP_HDF5_SONAME="${CLOTHLOOP_HDF5_SONAME}")

add_executable(clothloop main.cpp)
target_link_libraries(clothloop PRIVATE clothloop_app)
