clothloop_test(app_tests
  SOURCES episode_test.cpp
  LIBS nlohmann_json::nlohmann_json opencv_videoio opencv_core)
