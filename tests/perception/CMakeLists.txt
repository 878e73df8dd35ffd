file(GLOB perception_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
clothloop_test(perception_tests
  SOURCES ${perception_tests}
  LIBS clothloop_perception opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
  LABELS sanitize)
target_include_directories(perception_tests PRIVATE ${PROJECT_SOURCE_DIR}/perception/src)  # internals under test
