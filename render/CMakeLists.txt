# clothloop_render: OSMesa off-screen depth camera, RGB frames, sensor noise, overlays, video.
# OSMesa and OpenGL stay private: the public headers know meshes, cameras and images only.
file(GLOB render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(clothloop_render ${render_sources})
target_include_directories(clothloop_render PUBLIC include PRIVATE src)
target_link_libraries(clothloop_render
  PUBLIC clothloop_core clothloop_image_io opencv_core
  PRIVATE PkgConfig::OSMESA opencv_imgproc opencv_imgcodecs opencv_videoio spdlog::spdlog)
