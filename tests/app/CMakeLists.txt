clothloop_test(app_tests
  SOURCES episode_test.cpp benchmark_test.cpp calibration_test.cpp compare_test.cpp process_pool_test.cpp
          crash_consistency_test.cpp
  LIBS clothloop_app nlohmann_json::nlohmann_json opencv_videoio opencv_imgcodecs opencv_core)
# Hostile input to the commands: quick, so the sanitizer build runs them too (label sanitize).
clothloop_test(app_input_tests
  SOURCES hostile_input_app_test.cpp
  LABELS sanitize)
