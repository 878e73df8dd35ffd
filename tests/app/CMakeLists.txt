clothloop_test(app_tests
  SOURCES episode_test.cpp benchmark_test.cpp calibration_test.cpp compare_test.cpp process_pool_test.cpp
          crash_consistency_test.cpp
  LIBS clothloop_app nlohmann_json::nlohmann_json opencv_videoio opencv_imgcodecs opencv_core)
# Hostile input to the commands: quick, so the sanitizer build runs them too (label sanitize).
clothloop_test(app_input_tests
  SOURCES hostile_input_app_test.cpp
  LABELS sanitize)
# The typed episode log and its errors: quick (one bench run that reads a corrupt log).
clothloop_test(episode_log_tests
  SOURCES episode_log_test.cpp
  LIBS clothloop_app
  LABELS sanitize)
# The benchmark's statistics (Kaplan–Meier, bootstrap, sign test): pure computation, fast.
clothloop_test(statistics_tests
  SOURCES statistics_test.cpp
  LIBS clothloop_app
  LABELS sanitize)
# Suites of any size, shards, the Slurm script (runs the program on tiny scenes; seconds each).
clothloop_test(suite_tests
  SOURCES suite_test.cpp
  LIBS nlohmann_json::nlohmann_json)
# `bench --slurm` on a real single-node Slurm cluster (scripts/local_slurm.sh); skipped with a
# message where Slurm is not installed. Label slurm: not part of CI (docs/benchmark.md).
clothloop_test(slurm_tests
  SOURCES slurm_test.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS slurm)
# `--record`: episode.h5 read back with the HDF5 C library (one small episode, seconds).
clothloop_test(episode_recorder_tests
  SOURCES episode_recorder_test.cpp
  LIBS clothloop_sim PkgConfig::HDF5 nlohmann_json::nlohmann_json opencv_imgcodecs opencv_core)
# The look-ahead planner (issue 15 item 3): a folded cloth, its candidates simulated on one and
# two threads, one look-ahead episode (about a minute).
clothloop_test(lookahead_tests
  SOURCES lookahead_test.cpp
  LIBS clothloop_app)
