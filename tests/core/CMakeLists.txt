clothloop_test(core_tests
  SOURCES scene_test.cpp scene_massspring_test.cpp camera_test.cpp hostile_input_test.cpp table_test.cpp
          image_files_test.cpp
  LIBS clothloop_core clothloop_image_io opencv_imgcodecs
  LABELS sanitize)
